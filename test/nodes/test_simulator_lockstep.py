# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's lockstep protocol over DDS: pairing by stamp, timeouts, frame check."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu

from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.conversions import stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import RELIABLE, SimulatorNode
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

TORQUE = np.array([0.0, 0.002, -0.001])


class ScriptedController(Node):
    """Answers each imu sample with TORQUE, except the stamps in ``drop``; the steps in
    ``garbage`` get bytes that are no WrenchStamped."""

    def __init__(self, context, drop=(), wrong_frame_from=None, garbage=()):
        super().__init__('scripted_controller', context=context)
        self.drop, self.wrong_frame_from, self.stamps = set(drop), wrong_frame_from, []
        self.garbage = set(garbage)
        self.pub = self.create_publisher(WrenchStamped, 'wrench', RELIABLE)
        self.create_subscription(Imu, 'imu', self.on_imu, RELIABLE)

    def on_imu(self, msg: Imu) -> None:
        step = stamp_to_ns(msg.header.stamp) // 100_000_000
        self.stamps.append(step)
        if step in self.drop:
            return
        if step in self.garbage:  # a truncated wrench: the CDR of its header only
            self.pub.publish(b'\x00\x01\x00\x00' + bytes(8) + b'\x05\x00\x00\x00body\x00')
            return
        out = WrenchStamped()
        wrong = self.wrong_frame_from is not None and step >= self.wrong_frame_from
        out.header.stamp, out.header.frame_id = msg.header.stamp, 'imu' if wrong else 'body'
        out.wrench.torque.x, out.wrench.torque.y, out.wrench.torque.z = TORQUE.tolist()
        self.pub.publish(out)


def _simulator(context, **overrides):
    params = {'control_period': 0.1, 'dt': 0.05, 'lockstep_timeout': 0.3, **overrides}
    return SimulatorNode(context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in params.items()])


def _run(context, nodes, simulator, timeout=60.0):
    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    try:
        assert spin_until(executor, simulator.finished.done, timeout)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()



def _stepped(steps: int, *, free: set[int]) -> np.ndarray:
    """L after ``steps`` periods of the paper's case under TORQUE, zero torque at ``free``."""
    plant = RigidBodyPlant(InertiaTensor.from_values([10.0, 5.0, 1.0]),
                           np.array([1.0, 0.1, 0.1]), 0.05)
    for step in range(steps):
        plant.advance(np.zeros(3) if step in free else TORQUE, 0.1)
    return plant.momentum

def test_missing_replies_are_counted_and_step_with_zero_torque(context):
    simulator = _simulator(context, duration=2.0)
    controller = ScriptedController(context, drop={3, 7})
    _run(context, [simulator, controller], simulator)
    assert simulator.missed_replies == 2
    np.testing.assert_array_equal(simulator.plant.momentum, _stepped(20, free={3, 7}))


def test_wrench_in_another_frame_is_rejected_and_never_applied(context):
    simulator = _simulator(context, duration=0.5)
    controller = ScriptedController(context, wrong_frame_from=1)
    _run(context, [simulator, controller], simulator)
    assert simulator.rejected_frames == 4  # steps 1..4 answered in frame 'imu'
    assert simulator.missed_replies == 4  # so each of them stepped with zero torque
    np.testing.assert_array_equal(simulator.plant.momentum, _stepped(5, free={1, 2, 3, 4}))


def test_bytes_that_are_no_wrench_are_counted_and_never_applied(context):
    simulator = _simulator(context, duration=0.5)
    controller = ScriptedController(context, garbage={1, 2})
    _run(context, [simulator, controller], simulator)
    assert simulator.malformed == 2 and simulator.rejected_frames == 0
    assert simulator.missed_replies == 2  # each of them stepped with zero torque
    assert simulator.report(simulator.summary())['malformed_wrenches'] == 2
    np.testing.assert_array_equal(simulator.plant.momentum, _stepped(5, free={1, 2}))


def test_lockstep_closed_loop_is_deterministic(context):
    finals = []
    for _ in range(2):  # a generous timeout: on a loaded machine a late reply waits
        simulator = _simulator(context, duration=30.0, lockstep_timeout=30.0)
        controller = ControllerNode(context=context)
        _run(context, [simulator, controller], simulator)
        assert simulator.missed_replies == 0 and simulator.steps == 300
        finals.append(simulator.plant.momentum.copy())
    np.testing.assert_array_equal(finals[0], finals[1])
    assert np.linalg.norm(finals[0] - [1.0, 0.1, 0.1]) > 1e-3  # the servo acted


def test_realtime_holds_latest_torque_and_publishes_the_clock(context):
    from rclpy.clock import ClockType
    from rosgraph_msgs.msg import Clock as ClockMsg
    simulator = _simulator(context, mode='realtime', real_time_factor=20.0, duration=2.0)
    controller = ScriptedController(context)
    ticks: list[ClockMsg] = []
    controller.create_subscription(ClockMsg, '/clock', ticks.append, 10)
    _run(context, [simulator, controller], simulator)
    assert simulator.steps == 20
    clock = [stamp_to_ns(t.clock) for t in ticks]
    assert clock[-1] >= 1_500_000_000  # the last ticks may still be in flight at the end
    assert set(np.diff(clock)) == {100_000_000}  # one tick per control period
    # the torque was applied: the body left the free-body trajectory
    free = RigidBodyPlant(InertiaTensor.from_values([10.0, 5.0, 1.0]),
                          np.array([1.0, 0.1, 0.1]), 0.05)
    free.advance(np.zeros(3), 2.0)
    assert np.linalg.norm(simulator.plant.momentum - free.momentum) > 1e-3
    assert simulator.get_clock().clock_type == ClockType.ROS_TIME
