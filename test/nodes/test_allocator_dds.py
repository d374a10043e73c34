# SPDX-License-Identifier: Apache-2.0
"""The running ``allocator`` node fed through DDS as msm_controller feeds it: wrench in,
``commands`` (Float64MultiArray, joints order) and ``joint_commands`` (JointState, the wrench's
stamp) out; bad wrenches, saturation and ``available`` set at run time."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from support.diagnostics import first_status
from support.peer import reply

pytestmark = pytest.mark.dds

C, S = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
JOINTS = ['w1', 'w2', 'w3', 'w4']
AXES = np.array([[C, 0.0, -C, 0.0], [0.0, C, 0.0, -C], [S, S, S, S]])  # a pyramid of 4 wheels
LIMIT = 0.2  # per wheel, in its command unit (N·m per unit along its axis)
TORQUE = (0.03, -0.02, 0.05)  # N·m, well within the limits
MS = 1_000_000
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def allocator():
    """``python -m msm_ros.nodes.allocator`` (the ``msm_allocator`` entry point's main) with
    the pyramid, as a child process; killed at teardown."""
    flat = '[' + ', '.join(repr(float(v)) for v in AXES.ravel()) + ']'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'msm_ros.nodes.allocator', '--ros-args',
         '-p', f'joints:=[{", ".join(JOINTS)}]', '-p', f'actuator_axes:={flat}',
         '-p', f'actuator_limits:=[{LIMIT}]', '-p', 'diagnostics_period:=0.2'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    yield proc
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)


class Controller:
    """The wrench side (what msm_controller publishes) and the actuator side, in the test."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node('wrench_peer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.wrench = self.node.create_publisher(WrenchStamped, 'wrench', RELIABLE)
        self.commands: list[Float64MultiArray] = []
        self.joints: list[JointState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.outputs = [  # commands carry no stamp: paired with joint_commands by order
            self.node.create_subscription(Float64MultiArray, 'commands', self.commands.append,
                                          RELIABLE),
            self.node.create_subscription(JointState, 'joint_commands', self.joints.append,
                                          RELIABLE)]
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append,
                                      10)
        self.parameters = self.node.create_client(SetParameters, '/allocator/set_parameters')

    def send(self, stamp_ns: int, torque=TORQUE, frame_id: str = 'body') -> None:
        msg = WrenchStamped()
        msg.header.stamp = stamp_from_ns(stamp_ns)
        msg.header.frame_id = frame_id
        t = msg.wrench.torque
        t.x, t.y, t.z = torque
        self.wrench.publish(msg)

    def answer(self, stamp_ns: int, timeout: float = 2.0) -> tuple[np.ndarray, JointState] | None:
        """The commands and the joint_commands of the wrench stamped ``stamp_ns``."""
        def find() -> JointState | None:
            return next((j for j in self.joints if stamp_to_ns(j.header.stamp) == stamp_ns),
                        None)
        spin_until(self.executor, lambda: find() is not None
                   and len(self.commands) >= self.joints.index(find()) + 1, timeout)
        joint = find()
        if joint is None:
            return None
        return np.array(self.commands[self.joints.index(joint)].data), joint

    def connect(self, first_stamp: int, timeout: float = 30.0) -> tuple[np.ndarray, JointState]:
        """Once both outputs are matched, send wrenches under fresh stamps until one is
        answered (discovery takes a while)."""
        assert spin_until(self.executor, lambda: all(
            sub.get_publisher_count() for sub in self.outputs), timeout)
        spin_until(self.executor, lambda: False, 0.2)  # anything in flight arrives ...
        self.commands.clear()  # ... and is dropped: from here on the two lists pair up
        self.joints.clear()
        deadline = time.monotonic() + timeout
        stamp = first_stamp
        while True:
            self.send(stamp)
            stamp += MS
            if spin_until(self.executor, lambda: bool(self.commands and self.joints), 0.3):
                break
            assert time.monotonic() < deadline, 'allocator never answered'
        # both writers have delivered, so both have matched the readers now; an answer sent
        # before one had was lost on that topic only and unpaired the lists: pair afresh
        spin_until(self.executor, lambda: False, 0.2)
        self.commands.clear()
        self.joints.clear()
        self.send(stamp)
        found = self.answer(stamp)
        assert found is not None, 'allocator stopped answering'
        return found

    def status(self, predicate, timeout: float = 10.0) -> dict[str, str]:
        """Values (and level, message) of the first allocator status after now that
        satisfies ``predicate``."""
        return first_status(self.executor, self.diagnostics, lambda v: v['name'].startswith(
            'allocator') and predicate(v), timeout)

    def set(self, **values) -> list:
        assert self.parameters.wait_for_service(timeout_sec=20.0)
        request = SetParameters.Request(parameters=[
            Parameter(name, value=value).to_parameter_msg() for name, value in values.items()])
        answer = reply(self.executor, self.parameters, request, tries=4)  # idempotent
        assert answer is not None
        return answer.results


def test_wrench_becomes_commands_in_joint_order_with_its_stamp(context, allocator) -> None:
    peer = Controller(context)
    commands, joint = peer.connect(1000 * MS)
    # minimum norm u = Aᵀ(AAᵀ)⁻¹τ, and A u is the torque asked for
    np.testing.assert_allclose(commands, AXES.T @ np.linalg.solve(AXES @ AXES.T, TORQUE),
                               rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(AXES @ commands, TORQUE, rtol=0.0, atol=1e-15)
    assert list(joint.name) == JOINTS and list(joint.effort) == commands.tolist()
    assert not joint.position and not joint.velocity
    stamp = stamp_to_ns(joint.header.stamp)
    peer.send(stamp + 7 * MS, (0.0, 0.01, 0.0))
    later, joint = peer.answer(stamp + 7 * MS)
    assert stamp_to_ns(joint.header.stamp) == stamp + 7 * MS  # the wrench's stamp, not a clock
    np.testing.assert_allclose(AXES @ later, (0.0, 0.01, 0.0), rtol=0.0, atol=1e-15)
    status = peer.status(lambda v: v['input rate [Hz]'] != '0')
    assert status['level'] == 0 and status['unavailable'] == 'none' and status['rank'] == '3'
    assert allocator.poll() is None


@pytest.mark.parametrize('torque, fault', [((math.nan, 0.0, 0.01), 'non_finite'),
                                           ((0.0, -math.inf, 0.0), 'non_finite')])
def test_non_finite_wrench_gets_zero_commands_and_counted_reason(
        context, allocator, torque, fault) -> None:
    peer = Controller(context)
    _, joint = peer.connect(1000 * MS)
    bad = stamp_to_ns(joint.header.stamp) + MS
    peer.send(bad, torque)
    commands, _ = peer.answer(bad)
    assert commands.tolist() == [0.0] * 4  # motors off, never NaN
    status = peer.status(lambda v: v[f'rejected {fault}'] != '0')
    assert status['level'] == 1 and f'{fault} 1' in status['message']
    good, _ = peer.connect(bad + MS)  # and it goes on
    np.testing.assert_allclose(AXES @ good, TORQUE, rtol=0.0, atol=1e-15)
    assert all(np.all(np.isfinite(c.data)) for c in peer.commands)


def test_a_wrench_of_another_frame_is_ignored_and_counted(context, allocator) -> None:
    peer = Controller(context)
    _, joint = peer.connect(1000 * MS)
    stamp = stamp_to_ns(joint.header.stamp) + MS
    before = len(peer.commands)
    peer.send(stamp, (0.1, 0.0, 0.0), frame_id='camera')
    status = peer.status(lambda v: v['rejected wrong_frame'] != '0')
    assert status['level'] == 1 and 'wrong_frame 1' in status['message']
    assert len(peer.commands) == before and peer.answer(stamp, 0.2) is None


def test_bytes_that_are_no_wrench_are_ignored_and_counted(context, allocator) -> None:
    peer = Controller(context)
    _, joint = peer.connect(1000 * MS)
    before = len(peer.commands)
    peer.wrench.publish(b'\x00\x01\x00\x00garbage')  # a serialized message of no type
    status = peer.status(lambda v: v['rejected malformed'] != '0')
    assert status['level'] == 1 and 'malformed 1' in status['message']
    assert len(peer.commands) == before
    good, _ = peer.connect(stamp_to_ns(joint.header.stamp) + MS)
    np.testing.assert_allclose(AXES @ good, TORQUE, rtol=0.0, atol=1e-15)


def test_saturated_wrench_is_scaled_by_one_factor_within_limits(context, allocator) -> None:
    peer = Controller(context)
    _, joint = peer.connect(1000 * MS)
    stamp = stamp_to_ns(joint.header.stamp) + MS
    omega = np.array((0.3, -0.2, 0.5))
    big = np.cross(omega, (1.0, 2.0, -0.5))  # ⊥ ω, as the MSM torque; |τ| ≈ 1.2 N·m
    peer.send(stamp, big)
    commands, _ = peer.answer(stamp)
    assert np.max(np.abs(commands)) <= LIMIT and np.isclose(np.max(np.abs(commands)), LIMIT)
    delivered = AXES @ commands
    np.testing.assert_allclose(np.cross(delivered, big), 0.0, atol=1e-15)  # parallel ...
    assert abs(delivered @ omega) <= 1e-12 * np.linalg.norm(delivered) * np.linalg.norm(omega)
    status = peer.status(lambda v: float(v['saturation factor']) < 1.0)
    assert status['level'] == 1 and 'saturated' in status['message']
    assert max(float(status[f'utilisation {j}']) for j in JOINTS) == pytest.approx(1.0)


def test_available_set_at_run_time_reallocates_next_wrench(context, allocator) -> None:
    peer = Controller(context)
    before, joint = peer.connect(1000 * MS)
    assert before[1] != 0.0
    [result] = peer.set(available=[True, False, True, True])
    assert result.successful, result.reason
    stamp = stamp_to_ns(joint.header.stamp) + MS
    peer.send(stamp)
    after, _ = peer.answer(stamp)
    assert after[1] == 0.0  # the failed wheel gets nothing ...
    np.testing.assert_allclose(AXES @ after, TORQUE, rtol=0.0, atol=1e-15)  # the rest deliver
    status = peer.status(lambda v: v['unavailable'] != 'none')
    assert status['unavailable'] == 'w2' and 'unavailable: w2' in status['message']
    [refused] = peer.set(available=[True, False])
    assert not refused.successful and 'available needs 4' in refused.reason
    peer.send(stamp + MS)
    still, _ = peer.answer(stamp + MS)
    np.testing.assert_allclose(still, after, rtol=0.0, atol=1e-15)  # the refused set: no change
    [result] = peer.set(available=[True] * 4)
    peer.send(stamp + 2 * MS)
    restored, _ = peer.answer(stamp + 2 * MS)
    np.testing.assert_allclose(restored, before, rtol=0.0, atol=1e-15)
