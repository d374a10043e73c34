# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``managed: true``: msm_controller and msm_allocator as lifecycle nodes.

Every transition, parameters applied on configure, a zero command on deactivate, error and
shutdown (seen from another process too), and an activation that fails ending in the safe
state.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from msm_ros.nodes.allocator import AllocatorNode
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from support.failing_activation import FailingActivation
from support.peer import MS, Peer, reply, start_controller, torque

pytestmark = pytest.mark.dds

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _managed(cls, context, **values):
    overrides = [Parameter(k, value=v) for k, v in {'managed': True, **values}.items()]
    return cls(context=context, parameter_overrides=overrides)


def _topics(node) -> set[str]:
    return {pub.topic_name for pub in node.publishers}


def _services(node) -> set[str]:
    return {name for name, _ in node.get_service_names_and_types_by_node(
        node.get_name(), node.get_namespace())}


def _until(condition, timeout: float) -> bool:
    """Poll ``condition``: the graph cache fills in by discovery, no spinning needed."""
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            return False
        time.sleep(0.01)
    return True


def _zeros(wrenches: list[WrenchStamped]) -> list[WrenchStamped]:
    return [w for w in wrenches if not np.any(torque(w))]


def _quiet(peer: Peer, stamp: int) -> bool:
    """Whether a sample stamped ``stamp`` stays unanswered for 0.5 s."""
    peer.send(stamp)
    return peer.answer(stamp, 0.5) is None


def test_managed_controller_starts_unconfigured_with_the_lifecycle_services(context) -> None:
    node = _managed(ControllerNode, context)
    try:
        assert node.state == 'unconfigured' and not node.active
        assert '/wrench' not in _topics(node)
        lifecycle = {'/msm_controller/change_state', '/msm_controller/get_state',
                     '/msm_controller/get_available_transitions'}
        # the graph cache learns of the node's own services by discovery, a moment later
        assert _until(lambda: lifecycle <= _services(node), 10.0), _services(node)
    finally:
        node.destroy_node()


def test_unmanaged_controller_is_active_without_lifecycle_services(context) -> None:
    node = ControllerNode(context=context)
    try:
        assert node.state == 'active' and node.active and '/wrench' in _topics(node)
        # its parameter services discovered: the lifecycle ones would have been too
        assert _until(lambda: '/msm_controller/set_parameters' in _services(node), 10.0)
        assert not any(name.endswith('/change_state') for name in _services(node))
    finally:
        node.destroy_node()


def test_every_controller_transition_and_the_zero_on_deactivate(context) -> None:
    node = _managed(ControllerNode, context, imu_timeout=30.0)
    peer = Peer(context)
    peer.executor.add_node(node)
    assert node.trigger_configure() == SUCCESS and node.state == 'inactive'
    assert '/wrench' in _topics(node) and _quiet(peer, 1 * MS)  # inactive: no answer
    assert node.trigger_activate() == SUCCESS and node.state == 'active'
    first = peer.connect(10 * MS)
    assert np.linalg.norm(torque(first)) > 0.0
    last = stamp_to_ns(first.header.stamp)
    before = len(peer.wrenches)
    assert node.trigger_deactivate() == SUCCESS and node.state == 'inactive'
    zero = _zero_after(peer, before)  # stamped as the last sample answered
    assert zero is not None and stamp_to_ns(zero.header.stamp) == last
    assert _quiet(peer, last + 5 * MS)
    assert node.trigger_activate() == SUCCESS
    assert np.linalg.norm(torque(peer.connect(last + 10 * MS))) > 0.0
    assert node.trigger_deactivate() == SUCCESS
    assert node.trigger_cleanup() == SUCCESS and node.state == 'unconfigured'
    assert '/wrench' not in _topics(node) and not list(node.timers)
    assert node.trigger_configure() == SUCCESS  # configures again, from the parameters
    assert node.trigger_shutdown() == SUCCESS and node.state == 'finalized'
    assert '/wrench' not in _topics(node)


def test_shutdown_from_active_sends_the_zero_first(context) -> None:
    node = _managed(ControllerNode, context, imu_timeout=30.0)
    peer = Peer(context)
    peer.executor.add_node(node)
    node.trigger_configure()
    node.trigger_activate()
    last = stamp_to_ns(peer.connect(10 * MS).header.stamp)
    before = len(peer.wrenches)
    assert node.trigger_shutdown() == SUCCESS and node.state == 'finalized'
    zero = _zero_after(peer, before)
    assert zero is not None and stamp_to_ns(zero.header.stamp) == last
    assert len(_zeros(peer.wrenches[before:])) == 1


def test_read_only_parameter_applies_on_configure_and_not_after(context) -> None:
    node = _managed(ControllerNode, context)
    try:
        result = node.set_parameters([Parameter('diagnostics_period', value=0.7)])[0]
        assert result.successful  # unconfigured: taken, applied on configure
        assert node.trigger_configure() == SUCCESS
        assert 700_000_000 in {timer.timer_period_ns for timer in node.timers}
        refused = node.set_parameters([Parameter('diagnostics_period', value=1.0)])[0]
        assert not refused.successful and 'applied on configure' in refused.reason
        assert node.set_parameters([Parameter('gain', value=-0.2)])[0].successful  # live
        assert node.core.law.gain == -0.2
    finally:
        node.destroy_node()


def test_values_that_disagree_fail_configure_with_the_reason(context) -> None:
    node = _managed(ControllerNode, context, casimir='tanh',
                    casimir_reference_momentum=1e300)
    try:
        assert node.trigger_configure() == FAILURE and node.state == 'unconfigured'
        assert 'L_ref² and 2·L_ref·w finite' in str(node.failure)
        assert '/wrench' not in _topics(node)  # nothing of the failed configure is left
        node.set_parameters([Parameter('casimir_reference_momentum', value=1.0)])
        assert node.trigger_configure() == SUCCESS and node.failure is None
    finally:
        node.destroy_node()


def test_a_fault_in_an_unmanaged_configure_is_raised_as_it_was(context) -> None:
    class Broken(ControllerNode):
        def build(self) -> None:
            raise RuntimeError('no actuator bus')

    with pytest.raises(RuntimeError, match='no actuator bus'):
        Broken(context=context)


def test_an_activation_that_fails_sends_zero_and_ends_unconfigured(context) -> None:
    node = _managed(FailingActivation, context)
    peer = Peer(context)
    peer.executor.add_node(node)
    node.trigger_configure()
    assert spin_until(peer.executor, lambda: node.wrench_pub.get_subscription_count() > 0, 10)
    assert node.trigger_activate() == TransitionCallbackReturn.ERROR
    assert node.state == 'unconfigured' and not node.active
    assert spin_until(peer.executor, lambda: _zeros(peer.wrenches), 5.0)
    assert '/wrench' not in _topics(node) and _quiet(peer, 1 * MS)


def test_allocator_zeroes_its_commands_on_deactivate(context) -> None:
    node = _managed(AllocatorNode, context)
    peer = Peer(context)
    peer.executor.add_node(node)
    wrench = peer.node.create_publisher(WrenchStamped, 'wrench', RELIABLE)
    commands: list[Float64MultiArray] = []
    peer.node.create_subscription(Float64MultiArray, 'commands', commands.append, RELIABLE)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    stamp = 7 * MS
    while not commands and stamp < 200 * MS:  # until matched both ways
        wrench.publish(_wrench(stamp, (0.01, -0.02, 0.03)))
        spin_until(peer.executor, lambda: commands, 0.2)
        stamp += MS
    assert commands and np.any(commands[-1].data)
    spin_until(peer.executor, lambda: False, 0.3)  # the last answers arrive
    count = len(commands)
    assert node.trigger_deactivate() == SUCCESS
    assert spin_until(peer.executor, lambda: len(commands) > count, 5.0)
    assert not np.any(commands[count].data)
    wrench.publish(_wrench(stamp + MS, (0.01, 0.0, 0.0)))  # inactive: nothing
    assert not spin_until(peer.executor, lambda: len(commands) > count + 1, 0.5)


def test_allocator_joints_that_disagree_fail_configure(context) -> None:
    node = _managed(AllocatorNode, context, joints=['a', 'b'], actuator_axes=[1.0, 0.0],
                    actuator_limits=[1.0])
    try:
        assert node.trigger_configure() == FAILURE
        assert 'actuator_axes needs 3 × 2 numbers' in str(node.failure)
        node.set_parameters([Parameter('actuator_axes', value=[1.0, 0.0, 0.0, 1.0, 0.0, 0.0])])
        assert node.trigger_configure() == SUCCESS and node.core.joints == ('a', 'b')
    finally:
        node.destroy_node()


def _wrench(stamp_ns: int, torque_nm) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp_ns), 'body'
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = torque_nm
    return msg


# -- another process: the subscriber sees the zero ---------------------------------------
#: The state each transition the tests take ends in.
_GOALS = {Transition.TRANSITION_CONFIGURE: 'inactive', Transition.TRANSITION_ACTIVATE: 'active',
          Transition.TRANSITION_DEACTIVATE: 'inactive',
          Transition.TRANSITION_ACTIVE_SHUTDOWN: 'finalized'}


class Driver:
    """``ros2 lifecycle set`` in code: the standard services of a node in another process.

    A reply can be lost while the service's reply writer is still matching this client
    (:func:`support.peer.reply`): get_state is asked again, and a transition whose reply was
    lost is judged by the state it left.
    """

    def __init__(self, peer: Peer, node: str = '/msm_controller') -> None:
        self.peer = peer
        self.change = peer.node.create_client(ChangeState, f'{node}/change_state')
        self.get = peer.node.create_client(GetState, f'{node}/get_state')
        assert self.change.wait_for_service(timeout_sec=30.0)
        assert self.get.wait_for_service(timeout_sec=30.0)

    def set(self, transition: int) -> bool:
        request = ChangeState.Request(transition=Transition(id=transition))
        for _ in range(10):
            before = self.state()
            answer = reply(self.peer.executor, self.change, request)
            if answer is not None:
                return answer.success
            if self.state() != before:  # it took place; its reply was lost
                return self.state() == _GOALS[transition]
        raise AssertionError(f'no reply to transition {transition} in 10 tries')

    def state(self) -> str:
        answer = reply(self.peer.executor, self.get, GetState.Request(), tries=10)
        assert answer is not None, 'no reply to get_state in 10 tries'
        return answer.current_state.label


def _zero_after(peer: Peer, before: int) -> WrenchStamped | None:
    spin_until(peer.executor, lambda: _zeros(peer.wrenches[before:]), 10.0)
    return next(iter(_zeros(peer.wrenches[before:])), None)


def test_zero_on_deactivate_and_shutdown_reaches_another_process(context, processes) -> None:
    proc = start_controller(processes, 'managed:=true', 'imu_timeout:=30.0')
    peer = Peer(context)
    driver = Driver(peer)
    assert driver.state() == 'unconfigured'
    assert driver.set(Transition.TRANSITION_CONFIGURE) and driver.state() == 'inactive'
    assert driver.set(Transition.TRANSITION_ACTIVATE)
    last = stamp_to_ns(peer.connect(10 * MS).header.stamp)
    before = len(peer.wrenches)
    assert driver.set(Transition.TRANSITION_DEACTIVATE)
    zero = _zero_after(peer, before)
    assert zero is not None and stamp_to_ns(zero.header.stamp) == last
    assert _quiet(peer, last + 5 * MS)
    assert driver.set(Transition.TRANSITION_ACTIVATE)
    last = stamp_to_ns(peer.connect(last + 10 * MS).header.stamp)
    before = len(peer.wrenches)
    assert driver.set(Transition.TRANSITION_ACTIVE_SHUTDOWN)
    zero = _zero_after(peer, before)
    assert zero is not None and stamp_to_ns(zero.header.stamp) == last
    assert driver.state() == 'finalized' and proc.poll() is None
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0


def test_sigint_of_an_active_managed_controller_sends_the_zero(context, processes) -> None:
    proc = start_controller(processes, 'managed:=true', 'imu_timeout:=30.0')
    peer = Peer(context)
    driver = Driver(peer)
    assert driver.set(Transition.TRANSITION_CONFIGURE)
    assert driver.set(Transition.TRANSITION_ACTIVATE)
    last = stamp_to_ns(peer.connect(10 * MS).header.stamp)
    before = len(peer.wrenches)
    proc.send_signal(signal.SIGINT)  # the shutdown transition, then exit
    zero = _zero_after(peer, before)
    assert zero is not None and stamp_to_ns(zero.header.stamp) == last
    assert proc.wait(timeout=30) == 0


def test_a_failed_activation_zero_reaches_another_process(context, tmp_path) -> None:
    script = Path(__file__).parents[1] / 'support' / 'failing_activation.py'
    proc = subprocess.Popen(
        [sys.executable, str(script), '--ros-args', '-p', 'managed:=true'],
        env={**os.environ, 'PYTHONPATH': str(script.parents[1])},
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        peer = Peer(context)
        driver = Driver(peer)
        assert driver.set(Transition.TRANSITION_CONFIGURE)
        assert spin_until(peer.executor, lambda: peer.node.count_publishers('/wrench'), 30.0)
        spin_until(peer.executor, lambda: False, 0.5)  # matched both ways
        assert not driver.set(Transition.TRANSITION_ACTIVATE)  # the error transition
        assert _zero_after(peer, 0) is not None
        assert driver.state() == 'unconfigured'
        assert _quiet(peer, 1 * MS)
    finally:
        proc.kill()
        proc.wait(timeout=10)
