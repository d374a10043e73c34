# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Command authority: one source per command topic (pure, no rclpy).

The simulator (``wrench`` / ``joint_commands`` / ``magnetorquer/dipole``), the allocator
(``wrench``) and the controller (``imu``, ``imu/mag``) act on a topic only while exactly one
publisher is on it and it is ``command_source`` (``/namespace/name``, ``name`` in any
namespace, or empty: the first one seen): two streams mixed give a wrong τ_servo (eq. tau.servo.L).
:class:`CommandAuthority` judges each graph check (:class:`Verdict`); the shell
(:mod:`msm_ros.nodes.authority`) re-checks whenever the matched-publisher count changes.
Why graph checks, and the windows left: docs/faults-and-security.md (command authority).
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
    """Parse a ``command_source`` value.

    '' (the first publisher seen), ``/namespace/name`` or ``name``; a trailing ``/`` is no
    node name.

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
    """Whether the fully qualified ``node`` is the one ``source`` names.

    ``source`` is a ``command_source`` value or a latched name: the same name, or for a bare
    name the same last part.
    """
    if '/' in source:
        return '/' + source.lstrip('/') == node
    return node.rsplit('/', 1)[-1] == source


def _unknown(node: str) -> bool:
    return UNKNOWN_NAME in node or UNKNOWN_NAMESPACE in node


class CommandAuthority:
    """The verdict on one command ``topic`` from its publishers and ``command_source``.

    It also counts graph checks, blocks and samples.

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
        """Take a new ``command_source`` and re-judge the last publishers.

        Set back to '': the current sole publisher, if any, is latched afresh. Returns
        whether the verdict or its reason changed.
        """
        self.command_source = parse_source(command_source)
        self.latched = None
        return self._judge()

    def observe(self, publishers: Iterable[str], *, matched: int | None = None) -> bool:
        """Judge one graph check; return whether the verdict or its reason changed.

        ``publishers`` is the node of each publisher endpoint, fully qualified; ``matched``,
        if known, the subscription's matched-publisher count (a matched publisher the graph
        does not list yet blocks). Log and report a change.
        """
        self.checks += 1
        self.publishers = tuple(sorted(publishers))
        self._hidden = max(0, (matched or 0) - len(self.publishers))
        return self._judge()

    def admit(self) -> bool:
        """Count one sample that arrived; True = use it.

        Counted in :attr:`accepted`, else in :attr:`blocked`.
        """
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
        """A ``/diagnostics`` status: ERROR while blocking, the reason, and key/value pairs.

        (``publishers`` lists every publishing node, ``command_source`` the parameter), each
        key after ``prefix``.
        """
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
