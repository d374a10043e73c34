# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The rclpy wiring of :mod:`msm_ros.servo.authority`, shared by the nodes that take commands.

One :class:`~msm_ros.servo.authority.CommandAuthority` per guarded subscription, the
``command_source`` parameter, the ERROR log and the ``/diagnostics`` status (folded into the
node's own by :meth:`Authority.merge`). Per sample :meth:`Authority.guard` checks the
matched-publisher count, and the graph when it changed or every :data:`GRAPH_PERIOD` s; turning
to blocking calls ``on_block`` so that the node commands zero now. How it is checked:
docs/faults-and-security.md (How it is checked, and the windows left).
"""

from __future__ import annotations

from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.subscription import Subscription

from msm_ros.nodes.conversions import diagnostic_array
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.servo.authority import CommandAuthority, Verdict, node_name
from msm_ros.servo.core import Level

__all__ = ['Authority', 'GRAPH_PERIOD', 'DIAGNOSTICS_PERIOD']

#: s between two periodic graph checks (a swap of publishers that leaves the count alone).
GRAPH_PERIOD = 0.25
#: s between two statuses of a node without diagnostics of its own (the simulator).
DIAGNOSTICS_PERIOD = 1.0
_DROPPING = (Verdict.BLOCK, Verdict.PENDING)


class Authority:
    """``command_source`` over the subscriptions :meth:`guard` names on ``node``.

    ``on_block`` runs when a guarded topic turns to blocking. ``report`` publishes the
    node's ``/diagnostics`` status with :meth:`merge` folded in, and runs on every change;
    without it (the simulator) the status is this helper's own, published every
    :data:`DIAGNOSTICS_PERIOD` s and on every change.
    """

    def __init__(self, node: Node, params: ParameterSet, *,
                 on_block: Callable[[], None] | None = None,
                 report: Callable[[], None] | None = None,
                 status: Callable[[], tuple[int, str, list[tuple[str, str]]]] | None = None
                 ) -> None:
        self._node, self._params, self._on_block = node, params, on_block
        #: the node's own status under the guarded topics' (without ``report``), else OK
        self._status = status or (lambda: (Level.OK, 'ok', []))
        self._guards: list[tuple[Subscription, CommandAuthority, list[int]]] = []
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if report is None:
            self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
            node.create_timer(DIAGNOSTICS_PERIOD, self.publish, clock=steady)
        self._report_status = report or self.publish
        node.create_timer(GRAPH_PERIOD, self.check, clock=steady)
        params.add_on_change(self._on_change)

    @property
    def authorities(self) -> list[CommandAuthority]:
        """The command authority of each guarded subscription."""
        return [authority for _, authority, _ in self._guards]

    @property
    def blocking(self) -> bool:
        """Whether a guarded topic's samples are dropped now (BLOCK or PENDING)."""
        return any(a.verdict in _DROPPING for _, a, _ in self._guards)

    def guard(self, subscription: Subscription) -> Callable[[], bool]:
        """Put ``subscription`` under ``command_source``.

        Returns its per-sample check (True = use the sample).
        """
        authority = CommandAuthority(subscription.topic_name, self._params['command_source'])
        matched = [-1]  # the count at the last check, -1 = check on the next sample
        self._guards.append((subscription, authority, matched))
        count, admit = subscription.get_publisher_count, authority.admit

        def check() -> bool:
            if count() != matched[0] and self._check(subscription, authority, matched):
                authority.drop()  # taken before the recovery: dropped with the queue
                return False
            return admit()
        return check

    def check(self) -> None:
        """A graph check of every guarded topic."""
        for guard in self._guards:
            self._check(*guard)

    def _check(self, subscription: Subscription, authority: CommandAuthority,
               matched: list[int]) -> bool:
        """One graph check; True when it ends a block (the queue is then dropped)."""
        count = subscription.get_publisher_count()
        infos = self._node.get_publishers_info_by_topic(subscription.topic_name)
        before = authority.verdict
        changed = authority.observe(
            [node_name(i.node_namespace, i.node_name) for i in infos], matched=count)
        matched[0] = count if authority.settled else -1
        return changed and self._report(subscription, authority, before)

    def _on_change(self, changed: set[str]) -> None:
        if 'command_source' in changed:
            for subscription, authority, matched in self._guards:
                before = authority.verdict
                if authority.configure(self._params['command_source']):
                    self._report(subscription, authority, before)
                self._check(subscription, authority, matched)

    def _report(self, subscription: Subscription, authority: CommandAuthority,
                before: Verdict) -> bool:
        """Log and report a change.

        True when it ends a block: the samples still queued then came while it lasted (maybe from
        the publisher just gone) and are dropped.
        """
        logger = self._node.get_logger()
        if authority.verdict is Verdict.BLOCK:
            logger.error(authority.reason)
            if before is not Verdict.BLOCK and self._on_block is not None:
                self._on_block()
        else:
            logger.info(authority.reason)
        recovered = before in _DROPPING and authority.verdict is Verdict.ACCEPT
        if recovered:
            with subscription.handle:
                for _ in range(subscription.qos_profile.depth):
                    if subscription.handle.take_message(subscription.msg_type,
                                                        subscription.raw) is None:
                        break
                    authority.drop()
        self._report_status()
        return recovered

    def merge(self, level: int, message: str, values: list[tuple[str, str]]
              ) -> tuple[int, str, list[tuple[str, str]]]:
        """A node's status with the guarded topics' folded in.

        The worst level, a blocking reason first, their key/value pairs appended (``publishers``,
        ``command_source``…; those of a second topic prefixed with its name).
        """
        for index, authority in enumerate(self.authorities):
            own, reason, more = authority.status(prefix=f'{authority.topic} ' if index else '')
            if own > Level.OK:
                message = reason if message == 'ok' else f'{reason}; {message}'
            level, values = max(level, own), values + more
        return level, message, values

    def publish(self) -> None:
        """The helper's own ``/diagnostics`` status (nodes without one of their own)."""
        if self._guards:
            self._pub.publish(diagnostic_array(
                f'{self._node.get_name()}: command authority', *self.merge(*self._status()),
                hardware_id=', '.join(a.topic for a in self.authorities),
                stamp=self._node.get_clock().now().to_msg()))
