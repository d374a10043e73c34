# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Reaction wheels through DDS: msm_graph --wheels against the pure loop, and the wheel
allocator node with bad joint_states and a second joint_states publisher."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from msm_ros.analysis.replay_wheels import replay_wheels
from msm_ros.bag.cdr import IMU_TYPE, JOINT_STATE_TYPE, WRENCH_TYPE
from msm_ros.bag.reader import read_bag
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.nodes.allocator import AllocatorNode
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.wheels import WheelAllocator, simulate_wheel_loop

pytestmark = pytest.mark.dds

MS = 1_000_000
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
JOINTS = ['motor_x', 'motor_y', 'motor_z']
CASE_1 = {'inertia': [10.0, 5.0, 1.0], 'gain': 0.1, 'initial_angular_momentum': [1.0, 0.1, 0.1],
          'duration': 300.0, 'wheel_inertia': [0.05]}


def test_wheel_graph_follows_the_pure_loop_and_replays_exactly(tmp_path):
    path = tmp_path / 'wheels.yaml'
    path.write_text(json.dumps({'/**': {'ros__parameters': CASE_1}}))  # YAML ⊃ JSON
    out, bag = tmp_path / 'wheels.json', tmp_path / 'wheels.mcap'
    result = subprocess.run([sys.executable, '-m', 'msm_ros.nodes.graph', '--bag', str(bag),
                             '--wheels', '--params-file', str(path), '--summary-json', str(out)],
                            capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads(out.read_text())
    assert summary['steps'] == 3000 and summary['missed_replies'] == 0
    assert not any(summary['rejected_commands'].values())
    sigma = InertiaTensor.from_values(CASE_1['inertia'])
    wheels = WheelSet.from_values(np.eye(3), 0.05)
    plant = GyrostatPlant(sigma, wheels, WheelLimits.from_values(3, torque=1.0, speed=600.0),
                          CASE_1['initial_angular_momentum'], np.zeros(3), 0.1)
    allocator = WheelAllocator(wheels, np.ones(3), np.full(3, 600.0), np.zeros(3), 0.1,
                               np.zeros(3), 0.1, inertia=sigma)
    simulate_wheel_loop(MetriplecticLaw(sigma, 0.1), plant, allocator, 300.0)
    np.testing.assert_allclose(summary['angular_momentum'], plant.momentum, atol=1e-9)
    np.testing.assert_allclose(summary['wheels']['wheel_speeds'], plant.speeds, atol=1e-6)
    assert summary['wheels']['relative_inertial_momentum_drift'] < 1e-9
    assert abs(summary['relative_energy_drift']) < 1e-6
    recording = read_bag(bag)
    topics = {name: recording.topic(name, kind).log_time_ns for name, kind in (
        ('/wrench', WRENCH_TYPE), ('/joint_states', JOINT_STATE_TYPE), ('/imu', IMU_TYPE))}
    comparison = replay_wheels(recording.wrench('/wrench'), topics['/wrench'],
                               recording.joints('/joint_states'), topics['/joint_states'],
                               recording.imu('/imu'), topics['/imu'],
                               recording.joints('/joint_commands'), CASE_1)
    assert comparison['matched'] >= 3000 and comparison['mismatches'] == 0, comparison


class Peer:
    """The simulator and controller side of a wheel allocator, in the test's executor."""

    def __init__(self, context, allocator: AllocatorNode) -> None:
        self.node = rclpy.create_node('wheel_peer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(allocator)
        self.wrench = self.node.create_publisher(WrenchStamped, 'wrench', RELIABLE)
        self.states = self.node.create_publisher(JointState, 'joint_states', RELIABLE)
        self.imu = self.node.create_publisher(Imu, 'imu', RELIABLE)
        self.answers: dict[int, list[float]] = {}
        self.node.create_subscription(JointState, 'joint_commands', lambda m: self.answers.
                                      __setitem__(stamp_to_ns(m.header.stamp), list(m.effort)),
                                      RELIABLE)

    def send(self, stamp: int, speeds, names=JOINTS) -> list[float] | None:
        """joint_states, imu and a wrench under ``stamp``; the answer, if one comes."""
        state = JointState(name=list(names), velocity=list(speeds))
        imu, wrench = Imu(), WrenchStamped()
        for message in (state, imu, wrench):
            message.header.stamp = stamp_from_ns(stamp)
            message.header.frame_id = 'body'
        imu.angular_velocity.x, imu.angular_velocity.z = 0.1, 0.05
        wrench.wrench.torque.y = 0.01
        self.states.publish(state)
        self.imu.publish(imu)
        self.wrench.publish(wrench)
        spin_until(self.executor, lambda: stamp in self.answers, 1.0)
        return self.answers.get(stamp)

    def connect(self, stamp: int) -> int:
        """Send good samples under fresh stamps until one is answered with torques (the
        first ones may find no state yet: discovery)."""
        for _ in range(100):
            if any(self.send(stamp, [10.0, 20.0, 30.0]) or ()):
                return stamp
            stamp += MS
        raise AssertionError('allocator never answered')


def _allocator(context) -> AllocatorNode:
    return AllocatorNode(context=context, parameter_overrides=[
        Parameter('actuator_type', value='wheels'), Parameter('wheel_state_timeout', value=0.5)])


def test_bad_joint_states_give_zero_commands_counted_with_reason(context):
    allocator = _allocator(context)
    peer = Peer(context, allocator)
    stamp = peer.connect(1000 * MS)
    good = peer.answers[stamp]
    assert any(good) and all(map(math.isfinite, good))
    bad = [([1.0, 2.0], JOINTS), ([1.0, 2.0, 3.0], ['a', 'b', 'c']),
           ([1.0, math.nan, 3.0], JOINTS)]
    for speeds, names in bad:
        stamp += MS
        answer = None
        while answer is None:  # a lost sample is resent under the next stamp
            answer = peer.send(stamp, speeds, names)
            stamp += MS if answer is None else 0
        assert answer == [0.0, 0.0, 0.0]
    counts = {fault.value: n for fault, n in allocator.core.counts.items()}
    assert counts['bad_wheel_state'] >= 3
    assert all(all(map(math.isfinite, a)) for a in peer.answers.values())
    stamp = peer.connect(stamp + MS)  # a good state again: commands again
    assert peer.answers[stamp] == good


def test_a_second_joint_states_publisher_zeroes_the_commands(context):
    allocator = _allocator(context)
    peer = Peer(context, allocator)
    stamp = peer.connect(1000 * MS)
    rogue = rclpy.create_node('rogue_wheels', context=context)
    rogue.create_publisher(JointState, 'joint_states', RELIABLE)
    peer.executor.add_node(rogue)
    answer = peer.answers[stamp]
    for _ in range(200):  # blocked: the states are dropped, then stale → zero
        stamp += MS
        answer = peer.send(stamp, [10.0, 20.0, 30.0]) or answer
        if answer == [0.0, 0.0, 0.0]:
            break
    assert answer == [0.0, 0.0, 0.0]
    assert allocator.authority.blocking
