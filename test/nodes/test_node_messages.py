# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes publish serialized bytes (msm_ros.nodes.wire); a normal rclpy subscriber must
deserialise exactly the messages the nodes built as objects before: every field of the Imu
(frame, stamp, orientation, ω, covariances, no linear acceleration), of the WrenchStamped
(body frame, the sample's stamp, torque, zero force) and of /clock."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu

from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import controller_specs
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.conversions import set_stamp, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import RELIABLE, SimulatorNode
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs

pytestmark = pytest.mark.dds

SIMULATOR = {'duration': 1.0, 'control_period': 0.1, 'dt': 0.1, 'imu_frame_id': 'imu',
             'gyro_noise_std': 0.01, 'seed': 7, 'lockstep_timeout': 30.0}
CONTROLLER = {'imu_frame_id': 'imu', 'imu_timeout': 30.0}


def old_imu(frame_id: str, variance: float, stamp_ns: int, omega, quaternion) -> Imu:
    """The Imu the simulator built and restamped before it published bytes."""
    msg = Imu()
    msg.header.frame_id = frame_id
    msg.linear_acceleration_covariance[0] = -1.0
    for i in (0, 4, 8):
        msg.angular_velocity_covariance[i] = variance
    set_stamp(msg.header.stamp, stamp_ns)
    q, w = msg.orientation, msg.angular_velocity
    q.x, q.y, q.z, q.w = quaternion
    w.x, w.y, w.z = omega
    return msg


def old_wrench(frame_id: str, stamp_ns: int, torque) -> WrenchStamped:
    """The WrenchStamped the controller built before it published bytes."""
    msg = WrenchStamped()
    msg.header.frame_id = frame_id
    set_stamp(msg.header.stamp, stamp_ns)
    t = msg.wrench.torque
    t.x, t.y, t.z = torque
    return msg


class Listener(Node):
    """An ordinary subscriber of every topic of the loop (messages deserialised by rclpy)."""

    def __init__(self, context) -> None:
        super().__init__('listener', context=context)
        self.imu: list[Imu] = []
        self.wrench: list[WrenchStamped] = []
        self.clock: list[ClockMsg] = []
        self.create_subscription(Imu, 'imu', self.imu.append, RELIABLE)
        self.create_subscription(WrenchStamped, 'wrench', self.wrench.append, RELIABLE)
        self.create_subscription(ClockMsg, '/clock', self.clock.append, 10)


def expected_loop() -> tuple[dict[int, Imu], dict[int, WrenchStamped]]:
    """The same lockstep run on the pure cores, each sample and answer built as an object."""
    body = SimulatorCore(parse_parameters(simulator_specs(), SIMULATOR), lockstep=True)
    pipeline = ControllerCore.from_parameters(parse_parameters(controller_specs(), CONTROLLER))
    imu, wrench = {}, {}
    while True:
        sample = body.measure()
        imu[sample.stamp_ns] = old_imu('imu', 0.01 ** 2, sample.stamp_ns, sample.omega,
                                       sample.quaternion)
        reply = pipeline.on_sample(sample.stamp_ns, 'imu', sample.omega, now=0.0)
        assert reply.action is Action.PUBLISH
        wrench[sample.stamp_ns] = old_wrench('body', sample.stamp_ns, reply.torque)
        if body.done:  # the last sample is answered too, the body no longer steps
            return imu, wrench
        body.step(reply.torque)


def test_normal_subscriber_receives_the_same_messages(context) -> None:
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter(name, value=value) for name, value in SIMULATOR.items()])
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in CONTROLLER.items()])
    listener = Listener(context)
    executor = SingleThreadedExecutor(context=context)
    for node in (listener, simulator, controller):
        executor.add_node(node)
    try:
        assert spin_until(executor, simulator.finished.done, 60.0)
        spin_until(executor, lambda: False, 0.5)  # the last messages in flight
    finally:
        executor.shutdown()
        for node in (listener, simulator, controller):
            node.destroy_node()
    assert simulator.missed_replies == 0 and simulator.malformed == 0
    imu, wrench = expected_loop()
    received_imu = {stamp_to_ns(m.header.stamp): m for m in listener.imu}
    received_wrench = {stamp_to_ns(m.header.stamp): m for m in listener.wrench}
    assert sorted(received_imu) == sorted(imu) and len(imu) == 11
    assert sorted(received_wrench) == sorted(wrench)
    for stamp, expected in imu.items():
        assert received_imu[stamp] == expected, (stamp, received_imu[stamp], expected)
    for stamp, expected in wrench.items():
        assert received_wrench[stamp] == expected, (stamp, received_wrench[stamp], expected)
    # the re-sends of the handshake are the very same sample and answer
    assert all(m == imu[stamp_to_ns(m.header.stamp)] for m in listener.imu)
    assert all(m == wrench[stamp_to_ns(m.header.stamp)] for m in listener.wrench)
    ticks = [stamp_to_ns(m.clock) for m in listener.clock]
    assert ticks and set(ticks) <= set(imu)  # /clock: the sim time of each published sample
    assert np.diff(sorted(set(ticks))).min() == 100_000_000
