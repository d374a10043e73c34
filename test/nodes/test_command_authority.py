# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Command authority through DDS: a rogue rclpy node in the test process publishes on the
simulator's ``wrench``, the allocator's ``wrench`` or the controller's ``imu``; while it is
there the node commands zero torque and ``/diagnostics`` names both publishers; it recovers
when the rogue is destroyed, and ``command_source`` set at run time hands it authority.
Every wait is on an event (a status, a step, an answer), never on a duration."""

from __future__ import annotations

import subprocess
import sys

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState

from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import RELIABLE, SimulatorNode
from support.diagnostics import first_status

pytestmark = pytest.mark.dds

TORQUE, ROGUE, ZERO = (0.25, -0.5, 0.125), (3.0, 3.0, 3.0), (0.0, 0.0, 0.0)  # N·m, exact
WAIT = 60.0  # s: the bound of every event wait (a loaded machine), not a timing assertion
MS = 1_000_000


class Rig:
    """The nodes under test and their peers in one executor, and a /diagnostics inbox."""

    def __init__(self, context, *nodes: Node) -> None:
        self.executor = SingleThreadedExecutor(context=context)
        self.listener = rclpy.create_node('listener', context=context)
        self.inbox: list[DiagnosticArray] = []
        self.listener.create_subscription(DiagnosticArray, '/diagnostics', self.inbox.append,
                                          100)
        for node in (self.listener, *nodes):
            self.executor.add_node(node)

    def add(self, node: Node) -> Node:
        self.executor.add_node(node)
        return node

    def destroy(self, node: Node) -> None:
        self.executor.remove_node(node)
        node.destroy_node()

    def until(self, predicate) -> None:
        assert spin_until(self.executor, predicate, WAIT)

    def status(self, level: int, *publishers: str) -> dict:
        """The first status after now of ``level`` whose ``publishers`` are exactly these."""
        return first_status(self.executor, self.inbox, lambda v: v['level'] == level and sorted(
            v.get('publishers', '').split(', ')) == sorted(publishers), WAIT)


def wrench_source(context, name: str, torque, period: float = 0.01) -> Node:
    """A node publishing ``torque`` (body frame) on wrench every ``period`` s."""
    node = rclpy.create_node(name, context=context)
    pub = node.create_publisher(WrenchStamped, 'wrench', RELIABLE)
    msg = WrenchStamped()
    msg.header.frame_id = 'body'
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = torque
    node.create_timer(period, lambda: pub.publish(msg))
    return node


def answerer(context, name: str, torque) -> Node:
    """A lockstep controller: answers each imu sample with ``torque`` and its stamp."""
    node = rclpy.create_node(name, context=context)
    pub = node.create_publisher(WrenchStamped, 'wrench', RELIABLE)

    def answer(imu: Imu) -> None:
        out = WrenchStamped()
        out.header.stamp, out.header.frame_id = imu.header.stamp, 'body'
        out.wrench.torque.x, out.wrench.torque.y, out.wrench.torque.z = torque
        pub.publish(out)
    node.create_subscription(Imu, 'imu', answer, RELIABLE)
    return node


def simulator(context, **overrides) -> tuple[SimulatorNode, list]:
    """The simulator and the list of every torque it steps with (N·m, body frame)."""
    params = {'control_period': 0.02, 'dt': 0.02, **overrides}
    node = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter(name, value=value) for name, value in params.items()])
    steps: list[tuple[float, float, float]] = []
    step = node.core.step
    node.core.step = lambda torque: (steps.append(tuple(torque)), step(torque))[-1]
    return node, steps


def test_realtime_simulator_holds_zero_while_a_rogue_publishes(context):
    sim, steps = simulator(context, mode='realtime')
    rig = Rig(context, sim, wrench_source(context, 'ctl', TORQUE))
    rig.until(lambda: steps and steps[-1] == TORQUE)
    rogue = rig.add(wrench_source(context, 'rogue', ROGUE))  # appears mid-run
    status = rig.status(2, '/ctl', '/rogue')
    assert status['command_source'] == '' and '/rogue' in status['message']
    mark = len(steps)
    rig.until(lambda: len(steps) >= mark + 5)
    assert set(steps[mark:]) == {ZERO}  # zero torque held while both publish
    rig.destroy(rogue)
    rig.until(lambda: steps[-1] == TORQUE)  # the controller's torque again
    assert rig.status(0, '/ctl')['authorised source'] == '/ctl'
    assert ROGUE not in steps


def test_realtime_simulator_with_two_publishers_applies_nothing(context):
    sim, steps = simulator(context, mode='realtime')
    rig = Rig(context, sim, wrench_source(context, 'ctl', TORQUE))
    rogue = rig.add(wrench_source(context, 'rogue', ROGUE))
    rig.status(2, '/ctl', '/rogue')
    mark = len(steps)
    rig.until(lambda: len(steps) >= mark + 5)
    assert set(steps) == {ZERO}
    rig.destroy(rogue)
    rig.until(lambda: steps[-1] == TORQUE)
    assert ROGUE not in steps


def test_command_source_set_at_run_time_authorises_the_rogue(context):
    sim, steps = simulator(context, mode='realtime')
    ctl = wrench_source(context, 'ctl', TORQUE)
    rig = Rig(context, sim, ctl)
    rig.until(lambda: steps and steps[-1] == TORQUE)  # /ctl latched: the first one seen
    rig.add(wrench_source(context, 'rogue', ROGUE))
    rig.destroy(ctl)
    status = rig.status(2, '/rogue')  # alone, but not the authorised one
    assert '/ctl' in status['message'] and status['authorised source'] == '/ctl'
    mark = len(steps)
    rig.until(lambda: len(steps) >= mark + 5)
    assert set(steps[mark:]) == {ZERO}
    result, = sim.set_parameters([Parameter('command_source', value='rogue')])
    assert result.successful
    rig.until(lambda: steps[-1] == ROGUE)
    assert rig.status(0, '/rogue')['command_source'] == 'rogue'
    refused, = sim.set_parameters([Parameter('command_source', value='not a name')])
    assert not refused.successful and 'not a name' in refused.reason


def test_lockstep_steps_zero_torque_while_two_controllers_answer(context):
    sim, steps = simulator(context, control_period=0.1, dt=0.05, duration=3.0,
                           lockstep_timeout=0.2)
    rig = Rig(context, sim, answerer(context, 'ctl', TORQUE))
    rig.until(lambda: len(steps) >= 5)
    rogue = rig.add(answerer(context, 'rogue', ROGUE))  # a second controller, mid-run
    rig.until(lambda: sim.missed_replies >= 3)
    rig.destroy(rogue)
    rig.until(sim.finished.done)
    assert len(steps) == 30 and ROGUE not in steps
    assert steps.count(ZERO) == sim.missed_replies  # each blocked step: a counted timeout
    assert set(steps) == {TORQUE, ZERO} and steps[-1] == TORQUE  # resumed


def test_lockstep_does_not_start_while_two_controllers_answer(context):
    sim, steps = simulator(context, control_period=0.1, dt=0.05, duration=1.0,
                           lockstep_timeout=1.0)
    rig = Rig(context, sim, answerer(context, 'ctl', TORQUE))
    rogue = rig.add(answerer(context, 'rogue', ROGUE))
    rig.status(2, '/ctl', '/rogue')
    assert steps == []  # the handshake waits: nothing authorised has answered
    rig.destroy(rogue)
    rig.until(sim.finished.done)
    assert steps == [TORQUE] * 10  # the same run as with the controller alone


def imu_source(context, name: str) -> tuple[Node, callable]:
    node = rclpy.create_node(name, context=context)
    pub = node.create_publisher(Imu, 'imu', qos_profile_sensor_data)

    def send(stamp_ns: int) -> None:
        msg = Imu()
        msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp_ns), 'body'
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = 0.3, -0.2, 0.5
        pub.publish(msg)
    return node, send


class Answers:
    """A subscriber of ``topic`` keeping the ``values`` of each message by its stamp."""

    def __init__(self, context, rig: Rig, kind, topic: str, values) -> None:
        self.by_stamp: dict[int, tuple[float, ...]] = {}
        node = rig.add(rclpy.create_node(f'{topic}_listener', context=context))
        node.create_subscription(kind, topic, lambda m: self.by_stamp.setdefault(
            stamp_to_ns(m.header.stamp), tuple(values(m))), RELIABLE)
        self.rig = rig

    def answer(self, send, stamp_ns: int) -> tuple[float, ...] | None:
        """Send a sample (or a wrench) stamped ``stamp_ns`` and wait a little for its answer;
        None when none came (a best-effort sample lost, or discovery not done yet)."""
        send(stamp_ns)
        spin_until(self.rig.executor, lambda: stamp_ns in self.by_stamp, 0.5)
        return self.by_stamp.get(stamp_ns)

    def next_answer(self, send, start_ns: int, predicate=lambda _: True):
        """Fresh samples from ``start_ns`` on until an answer satisfies ``predicate``:
        (its stamp, its values)."""
        stamp = start_ns
        for _ in range(int(WAIT / 0.5)):
            stamp += MS
            values = self.answer(send, stamp)
            if values is not None and predicate(values):
                return stamp, values
        raise AssertionError('no such answer')


def _torque(wrench: WrenchStamped) -> tuple[float, float, float]:
    t = wrench.wrench.torque
    return t.x, t.y, t.z


def test_controller_answers_zero_while_a_second_imu_publishes(context):
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('diagnostics_period', value=0.2), Parameter('imu_timeout', value=30.0)])
    driver, send = imu_source(context, 'imu_driver')
    rig = Rig(context, controller, driver)
    wrenches = Answers(context, rig, WrenchStamped, 'wrench', _torque)
    stamp, first = wrenches.next_answer(send, 1000 * MS)
    assert first != ZERO
    rogue, rogue_send = imu_source(context, 'rogue_imu')  # appears mid-run
    rig.add(rogue)
    stamp, _ = wrenches.next_answer(send, stamp, lambda torque: torque == ZERO)
    status = rig.status(2, '/imu_driver', '/rogue_imu')
    assert '/rogue_imu' in status['message'] and status['command_source'] == ''
    for _ in range(3):  # every sample of either source gets zero while both publish
        stamp, torque = wrenches.next_answer(send, stamp)
        assert torque == ZERO
        stamp, torque = wrenches.next_answer(rogue_send, stamp)
        assert torque == ZERO
    rig.destroy(rogue)
    wrenches.next_answer(send, stamp, lambda torque: torque != ZERO)  # recovered
    assert rig.status(0, '/imu_driver')['authorised source'] == '/imu_driver'


def test_controller_with_two_imus_from_start_never_answers(context):
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('diagnostics_period', value=0.2), Parameter('imu_timeout', value=30.0)])
    driver, send = imu_source(context, 'imu_driver')
    rogue, _ = imu_source(context, 'rogue_imu')
    rig = Rig(context, controller, driver, rogue)
    wrenches = Answers(context, rig, WrenchStamped, 'wrench', _torque)
    rig.status(2, '/imu_driver', '/rogue_imu')
    stamp, torque = wrenches.next_answer(send, 1000 * MS)
    assert torque == ZERO and set(wrenches.by_stamp.values()) == {ZERO}
    rig.destroy(rogue)
    wrenches.next_answer(send, stamp, lambda torque: torque != ZERO)


def test_allocator_commands_zero_while_a_second_wrench_publishes(context):
    """The allocator as a child process: another participant, and the EventsExecutor."""
    proc = subprocess.Popen([sys.executable, '-m', 'msm_ros.nodes.allocator', '--ros-args',
                             '-p', 'diagnostics_period:=0.2'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ctl = rclpy.create_node('ctl', context=context)
        rig = Rig(context, ctl)
        pub = ctl.create_publisher(WrenchStamped, 'wrench', RELIABLE)

        def send(stamp_ns: int) -> None:
            msg = WrenchStamped()
            msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp_ns), 'body'
            msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = TORQUE
            pub.publish(msg)
        efforts = Answers(context, rig, JointState, 'joint_commands', lambda m: m.effort)
        stamp, first = efforts.next_answer(send, 1000 * MS)
        assert first == TORQUE  # the identity actuators: commands = torque
        rogue = rig.add(wrench_source(context, 'rogue', ROGUE))  # appears mid-run
        stamp, _ = efforts.next_answer(send, stamp, lambda commands: commands == ZERO)
        status = rig.status(2, '/ctl', '/rogue')
        assert status['command_source'] == '' and '/rogue' in status['message']
        for _ in range(3):
            stamp, commands = efforts.next_answer(send, stamp)
            assert commands == ZERO
        rig.destroy(rogue)
        efforts.next_answer(send, stamp, lambda commands: commands == TORQUE)
        rig.status(0, '/ctl')
        assert proc.poll() is None
        proc.terminate()  # SIGTERM: a clean exit, the log complete
        log, _ = proc.communicate(timeout=WAIT)
        assert any('ERROR' in line and '/ctl, /rogue' in line for line in log.splitlines())
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
