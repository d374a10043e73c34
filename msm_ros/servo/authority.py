# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Command authority: one source per command topic (pure, no rclpy; issue 12).

The simulator (``wrench`` / ``joint_commands`` / ``magnetorquer/dipole``), the allocator
(``wrench``) and the controller (``imu``, ``imu/mag``) act on a topic only while exactly one
publisher is on it and it is the authorised node: two streams mixed into one give a wrong
torque (two controllers' τ_servo of eq. tau.servo.L alternating, or two gyros' ω). The
authorised node is ``command_source``: a node name, ``/namespace/name`` (that node only) or
``name`` (a node of that name in any namespace); empty = the first publisher seen, latched
by its fully qualified name (a restarted controller keeps its authority, a second one
never gets it).

:class:`CommandAuthority` judges each graph check (the publishing node of every publisher
endpoint, ``/namespace/name``): :attr:`Verdict.ACCEPT` (one publisher, the authorised one),
:attr:`Verdict.BLOCK` (a second publisher, or an unauthorised one), :attr:`Verdict.NONE`
(no publisher) or :attr:`Verdict.PENDING` (one publisher the graph does not name yet, while
another node is authorised, for the few ms until it does). On either the node shells drop
the samples and command zero torque (only BLOCK is an ERROR);
:attr:`CommandAuthority.reason` names every publishing node.

Why graph checks and not per-sample attribution: rclpy Jazzy (7.1) hands a subscription
callback of two arguments a MessageInfo with ``source_timestamp``, ``received_timestamp``,
``publication_sequence_number`` and ``reception_sequence_number`` only: no
``publisher_gid`` (measured, rclpy 7.1.6), so a sample cannot be traced to its publisher;
and the EventsExecutor the executables spin serves neither MessageInfo callbacks nor matched
events (:mod:`msm_ros.nodes.runtime`). Hence also: while two publishers are on the topic
nothing can be accepted, even from the authorised one (their samples cannot be told
apart); ``command_source`` decides which one is accepted once it is alone. The shell
(:mod:`msm_ros.nodes.authority`) compares the subscription's matched-publisher count (under
a µs) with the one of the last check on every sample and re-checks the graph when it
changed; a DDS reader matches a writer before it takes any of its samples (measured: none
of 9 894 samples of a rogue started in another process arrived before the count rose), so a
second publisher's samples are never used. The windows left:

* a swap between two samples (the authorised publisher gone and another one matched, the
  count unchanged) is seen at the next periodic check (``GRAPH_PERIOD`` of the shell);
* the shell drops what the subscription holds when a block ends, so of a rogue that left
  only samples still in flight in the transport (from another process) can come after;
* a writer killed without a goodbye stays matched until its DDS lease expires, and blocks
  until then;
* a participant that uses the authorised node's name is indistinguishable from it (DDS
  without security authenticates nobody; docs/faults-and-security.md).

The graph lists a publisher before it knows its node (rmw's ``_NODE_NAME_UNKNOWN_``, for some
30 ms after a new participant's writer matched), and may not list a matched one yet: such a
check is unsettled (:attr:`CommandAuthority.settled`) and the shell re-checks on every
sample until it settles. Alone and with nobody latched yet it is the first publisher and is
accepted (latched once named); alone while another node is authorised it is PENDING; with
another publisher it is a second one: BLOCK.
"""

from __future__ import annotations

import enum
import re
from collections.abc import Iterable

from msm_ros.servo.core import Level

__all__ = ['Verdict', 'CommandAuthority', 'parse_source', 'is_source', 'node_name',
           'UNKNOWN_NAME', 'UNKNOWN_NAMESPACE']

#: What rmw_dds_common's graph cache names an endpoint whose node it does not know yet.
UNKNOWN_NAME = '_NODE_NAME_UNKNOWN_'
UNKNOWN_NAMESPACE = '_NODE_NAMESPACE_UNKNOWN_'

_TOKEN = r'[A-Za-z_][A-Za-z0-9_]*'
_SOURCE = re.compile(rf'/?(?:{_TOKEN}/)*{_TOKEN}')


class Verdict(str, enum.Enum):
    """What a command topic's samples are worth now."""

    NONE = 'no publisher'
    ACCEPT = 'accept'
    PENDING = 'pending'  # one publisher the graph does not name yet: dropped, no alarm
    BLOCK = 'block'


def parse_source(value: str) -> str:
    """A ``command_source`` value: '' (the first publisher seen), ``/namespace/name`` or
    ``name``; a trailing ``/`` is no node name.

    Raises:
        ValueError: naming the value.
    """
    if not isinstance(value, str):
        raise TypeError(f'must be a string, got {value!r}')
    if value and not _SOURCE.fullmatch(value):
        raise ValueError('must be empty (the first publisher seen) or a node name, '
                         f'/namespace/name or name, got {value!r}')
    return value


def node_name(namespace: str, name: str) -> str:
    """The fully qualified name of a node: ``/namespace/name`` (``/name`` in ``/``)."""
    return f'{namespace.rstrip("/")}/{name}'


def is_source(source: str, node: str) -> bool:
    """Whether the fully qualified ``node`` is the one ``source`` (a ``command_source``
    value or a latched name) names: the same name, or for a bare name the same last part."""
    if '/' in source:
        return '/' + source.lstrip('/') == node
    return node.rsplit('/', 1)[-1] == source


def _unknown(node: str) -> bool:
    return UNKNOWN_NAME in node or UNKNOWN_NAMESPACE in node


class CommandAuthority:
    """The verdict on one command ``topic`` from its publishers (graph checks) and
    ``command_source``; counters of checks, blocks and samples.

    Attributes:
        publishers: the node of every publisher endpoint at the last check, sorted (a node
            with two publishers, or two nodes of one name, appear twice).
        verdict, reason: the decision and its explanation (names every publishing node).
        latched: with ``command_source`` empty, the first publisher seen (else None).
        settled: False while the graph does not name every matched publisher yet.
        checks, blocks: graph checks made; changes into a blocking verdict.
        accepted, blocked: samples let through / dropped (:meth:`admit`).
    """

    def __init__(self, topic: str, command_source: str = '') -> None:
        self.topic = topic
        self.command_source = parse_source(command_source)
        self.latched: str | None = None
        self.publishers: tuple[str, ...] = ()
        self._hidden = 0
        self.verdict = Verdict.NONE
        self.reason = f'no publisher on {topic}'
        self.settled = True
        self.checks = self.blocks = self.accepted = self.blocked = 0

    @property
    def authorised(self) -> str | None:
        """The node whose samples are accepted: ``command_source``, else the latched one."""
        return self.command_source or self.latched

    def configure(self, command_source: str) -> bool:
        """A new ``command_source`` (set back to '': the current sole publisher, if any, is
        latched afresh); re-judged on the last publishers. Returns whether the verdict or
        its reason changed."""
        self.command_source = parse_source(command_source)
        self.latched = None
        return self._judge()

    def observe(self, publishers: Iterable[str], *, matched: int | None = None) -> bool:
        """One graph check: ``publishers`` (the node of each publisher endpoint, fully
        qualified) and, if known, the subscription's matched-publisher count (a matched
        publisher the graph does not list yet blocks). Returns whether the verdict or its
        reason changed (log and report it then)."""
        self.checks += 1
        self.publishers = tuple(sorted(publishers))
        self._hidden = max(0, (matched or 0) - len(self.publishers))
        return self._judge()

    def admit(self) -> bool:
        """One sample arrived: True = use it (counted in :attr:`accepted`, else in
        :attr:`blocked`)."""
        if self.verdict is Verdict.ACCEPT:
            self.accepted += 1
            return True
        self.blocked += 1
        return False

    def drop(self) -> None:
        """One sample dropped whatever the verdict (queued while a block lasted)."""
        self.blocked += 1

    def _judge(self) -> bool:
        nodes, hidden = self.publishers, self._hidden
        self.settled = not hidden and not any(_unknown(node) for node in nodes)
        if (not self.command_source and self.latched is None and len(nodes) == 1
                and self.settled):
            self.latched = nodes[0]
        verdict, reason = self._decide(nodes, hidden)
        changed = (verdict, reason) != (self.verdict, self.reason)
        if changed and verdict is Verdict.BLOCK and self.verdict is not Verdict.BLOCK:
            self.blocks += 1
        self.verdict, self.reason = verdict, reason
        return changed

    def _decide(self, nodes: tuple[str, ...], hidden: int) -> tuple[Verdict, str]:
        count = len(nodes) + hidden
        named = ', '.join(nodes) + (f' and {hidden} not yet in the graph' if hidden else '')
        if not count:
            return Verdict.NONE, f'no publisher on {self.topic}'
        if count > 1:
            return Verdict.BLOCK, (
                f'{count} publishers on {self.topic}: {named}; zero command until one is '
                f'left (the authorised one: {self._authorised_text()})')
        authorised = self.authorised
        if not self.settled:
            if authorised is None:  # the first publisher: latched once the graph names it
                return Verdict.ACCEPT, (f'{self.topic} from the first publisher, which the '
                                        'ROS graph does not name yet')
            return Verdict.PENDING, (f'{self.topic} from a publisher the ROS graph does not '
                                     f'name yet ({named}): dropped until it is known to be '
                                     f'{self._authorised_text()}')
        if authorised is not None and is_source(authorised, nodes[0]):
            return Verdict.ACCEPT, f'{self.topic} from {nodes[0]}'
        return Verdict.BLOCK, (f'{self.topic} from {nodes[0]}, not the authorised '
                               f'{self._authorised_text()}: zero command')

    def _authorised_text(self) -> str:
        if self.command_source:
            return f'{self.command_source} (command_source)'
        if self.latched is not None:
            return f'{self.latched} (the first publisher seen)'
        return 'none yet (command_source empty: the first publisher alone)'

    def status(self, prefix: str = '') -> tuple[Level, str, list[tuple[str, str]]]:
        """A ``/diagnostics`` status: ERROR while blocking, the reason, and key/value pairs
        (``publishers`` lists every publishing node, ``command_source`` the parameter), each
        key after ``prefix``."""
        level = {Verdict.BLOCK: Level.ERROR, Verdict.PENDING: Level.WARN}.get(self.verdict,
                                                                            Level.OK)
        return level, self.reason, [(prefix + key, value) for key, value in [
            ('command topic', self.topic),
            ('publishers', ', '.join(self.publishers) or 'none'),
            ('command_source', self.command_source),
            ('authorised source', self.authorised or 'none yet'),
            ('authority', self.verdict.value),
            ('authority accepted samples', str(self.accepted)),
            ('authority blocked samples', str(self.blocked)),
            ('authority blocks', str(self.blocks)),
            ('authority graph checks', str(self.checks))]]
