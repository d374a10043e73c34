# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Where a stream ends or starts: the watchdog zero's stamp, B-dot's memory, wrench_timeout."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import controller_specs
from msm_ros.errors import ConfigError
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import SimulatorNode
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.parameters import check_simulator, simulator_specs

MS = 1_000_000


def _core(**options) -> ControllerCore:
    return ControllerCore.from_parameters(parse_parameters(controller_specs(), options))


def test_watchdog_zero_carries_the_last_samples_stamp():
    core = _core(imu_timeout=0.5)
    for k in range(1, 4):  # sim time stamps: 1, 2, 3 ms, received 10 ms apart
        assert core.on_sample(k * MS, 'body', (0.1, 0.2, 0.3), now=0.01 * k).action \
            is Action.PUBLISH
    reply = core.poll(1.0)
    assert reply.action is Action.ZERO and reply.torque == (0.0, 0.0, 0.0)
    assert reply.stamp_ns == 3 * MS


@pytest.mark.dds
def test_controller_node_stamps_its_watchdog_zero_in_sim_time(context):
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('imu_timeout', value=0.3)])
    peer = _Peer(context)
    executor = SingleThreadedExecutor(context=context)
    for node in (controller, peer.node):
        executor.add_node(node)
    try:
        stamp = 5 * MS  # a simulation's stamps: far from the wall clock
        peer.send(stamp)
        while not spin_until(executor, lambda s=stamp: s in peer.stamps, 0.2):
            stamp += MS  # until discovery lets the first sample through
            assert stamp < 200 * MS, 'controller never answered'
            peer.send(stamp)
        assert spin_until(executor, lambda: peer.zeros, 10.0), 'no watchdog zero'
        assert peer.zeros == [stamp]
    finally:
        executor.shutdown()


class _Peer:
    """A simulator's side of the controller: imu out, wrench in."""

    def __init__(self, context) -> None:
        import rclpy
        self.node = rclpy.create_node('sim_peer', context=context)
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.imu = self.node.create_publisher(Imu, 'imu', reliable)
        self.stamps: list[int] = []
        self.zeros: list[int] = []
        self.node.create_subscription(WrenchStamped, 'wrench', self._on_wrench, reliable)

    def send(self, stamp_ns: int) -> None:
        msg = Imu()
        msg.header.stamp = stamp_from_ns(stamp_ns)
        msg.header.frame_id = 'body'
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = 0.1, 0.2, 0.3
        self.imu.publish(msg)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        t = msg.wrench.torque
        (self.stamps if (t.x, t.y, t.z) != (0.0, 0.0, 0.0) else self.zeros).append(
            stamp_to_ns(msg.header.stamp))


def test_bdot_forgets_the_old_field_when_the_imu_stream_ends():
    core = _core(actuation='magnetorquer', bdot_gain=1e4, imu_timeout=0.5)
    core.on_field(0, 'body', (1e-5, 0.0, 0.0), now=0.0)
    core.on_sample(0, 'body', (0.1, 0.2, 0.3), now=0.0)
    core.on_field(100 * MS, 'body', (1e-5, 2e-6, 0.0), now=0.1)
    live = core.on_sample(100 * MS, 'body', (0.1, 0.2, 0.3), now=0.1)
    assert live.dipole[1] == pytest.approx(-1e4 * 2e-5)  # −k dB/dt of the old stream
    zero = core.poll(1.0)
    assert zero.action is Action.ZERO and 'B-dot field derivative reset' in zero.log
    # a new stream 10 s later, stamps going on: its first field sample has no derivative
    core.on_field(10_000 * MS, 'body', (-1e-5, 0.0, 0.0), now=10.0)
    reply = core.on_sample(10_000 * MS, 'body', (0.1, 0.2, 0.3), now=10.0)
    assert reply.log.startswith('new imu stream') and reply.dipole == (0.0, 0.0, 0.0)
    core.on_field(10_100 * MS, 'body', (-1e-5, 1e-6, 0.0), now=10.1)
    reply = core.on_sample(10_100 * MS, 'body', (0.1, 0.2, 0.3), now=10.1)
    assert reply.dipole[1] == pytest.approx(-1e4 * 1e-5)  # the new stream's own derivative


def _simulator(**options) -> dict:
    return parse_parameters(simulator_specs(), {'mode': 'realtime', **options})


def test_wrench_timeout_below_the_sample_period_is_refused():
    with pytest.raises(ConfigError, match=r'wrench_timeout 0\.05 s is shorter than the '
                                          r'sample period 0\.1 s'):
        check_simulator(_simulator(wrench_timeout=0.05))
    with pytest.raises(ConfigError, match=r'sample period 0\.01 s'):  # 100 Hz imu at 1×
        check_simulator(_simulator(imu_rate=100.0, wrench_timeout=0.005))
    with pytest.raises(ConfigError, match=r'sample period 0\.2 s'):  # half speed: 0.2 wall s
        check_simulator(_simulator(real_time_factor=0.5, wrench_timeout=0.15))
    check_simulator(_simulator(wrench_timeout=0.0))  # 0 holds forever
    check_simulator(_simulator(wrench_timeout=0.1))
    check_simulator(_simulator(mode='lockstep', wrench_timeout=0.05))  # unused in lockstep


def test_short_wrench_timeout_refused_at_start_up_and_on_set(context):
    with pytest.raises(ConfigError, match='shorter than the sample period'):
        SimulatorNode(context=context, parameter_overrides=[
            Parameter('mode', value='realtime'), Parameter('wrench_timeout', value=0.01)])
    node = SimulatorNode(context=context, parameter_overrides=[
        Parameter('mode', value='realtime')])
    try:
        # a tenth of real time: 1 wall s between samples, longer than wrench_timeout 0.5 s
        result = node.set_parameters([Parameter('real_time_factor', value=0.1)])[0]
        assert not result.successful and 'sample period 1 s' in result.reason
        assert node.params['real_time_factor'] == 1.0
        assert node.set_parameters([Parameter('wrench_timeout', value=0.0)])[0].successful
        assert node.set_parameters([Parameter('real_time_factor', value=0.1)])[0].successful
    finally:
        node.destroy_node()
