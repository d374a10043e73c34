# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The contract of a node's pure core, written once: input in, reply out, poll, diagnostics.

Each node (``msm_controller``, ``msm_simulator``, ``msm_allocator``) is a thin rclpy shell
around a :class:`NodeCore` subclass in a folder of its own (:mod:`msm_ros.controller`,
:mod:`msm_ros.simulator`, :mod:`msm_ros.allocator`). Times are seconds of the node's steady
clock, passed in: a core reads no clock, so tests and the replay drive it exactly.
"""

from __future__ import annotations

import abc
import enum
import math
from collections.abc import Hashable

__all__ = ['NodeCore', 'ThrottledLog', 'LOG_PERIOD', 'Level', 'Watchdog', 'WatchdogState']

#: s between two log lines about the same cause, in every node.
LOG_PERIOD = 5.0


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2


class ThrottledLog:
    """Lets one log line per cause through every ``period`` s (the callers count events)."""

    def __init__(self, period: float = LOG_PERIOD) -> None:
        self.period = period
        self._last: dict[Hashable, float] = {}

    def due(self, cause: Hashable, now: float) -> bool:
        """Whether a line about ``cause`` may go out at ``now`` (and, if so, mark it sent)."""
        if now - self._last.get(cause, -math.inf) <= self.period:
            return False
        self._last[cause] = now
        return True


class NodeCore(abc.ABC):
    """The pure core of one node: everything it decides, without ROS.

    A subclass offers, for its node:

    - ``on_<input>(..., *, now)`` for each input (an IMU sample, a command): the reply,
      a typed tuple saying what to publish (or nothing) and an optional log line;
    - :meth:`poll` for what is owed without an input (a watchdog, a timeout);
    - :meth:`diagnostics` for one ``/diagnostics`` report: (level, message, key/values).

    Log lines go through :attr:`log` (one :class:`ThrottledLog`, :data:`LOG_PERIOD`), so no
    cause floods the node's log; the shell logs what a reply carries and publishes.
    """

    def __init__(self) -> None:
        self.log = ThrottledLog()

    def poll(self, now: float) -> object | None:
        """What is owed at ``now`` without an input (None: nothing)."""
        del now
        return None

    @abc.abstractmethod
    def diagnostics(self, now: float) -> tuple[Level, str, list[tuple[str, str]]]:
        """Level, message and key/value pairs of the report of the window ending at ``now``."""


class WatchdogState(str, enum.Enum):
    """Where the watchdog stands."""

    WAITING = 'waiting'      # no sample yet
    ACTIVE = 'active'        # samples arrive within the timeout
    TIMED_OUT = 'timed_out'  # silent for longer than the timeout; torque zeroed


#: looked up once: an enum member read from its class costs ~0.2 µs on Python 3.11, and
#: :meth:`Watchdog.feed` runs for every sample
_ACTIVE = WatchdogState.ACTIVE


class Watchdog:
    """No sample for ``timeout`` s → zero the torque once, then stay quiet until data returns.

    Times are seconds of a monotonic clock. :meth:`poll` returns True exactly once per
    silence, at the first poll after the timeout: the caller publishes zero torque then.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.state = WatchdogState.WAITING
        self.last_sample: float | None = None
        self.trips = 0

    def feed(self, now: float) -> None:
        """A sample arrived at ``now`` (s)."""
        self.last_sample = now
        self.state = _ACTIVE

    def poll(self, now: float) -> bool:
        """Check the timeout at ``now`` (s); True once per silence, when it trips."""
        last = self.last_sample  # set by feed(), which also makes the state ACTIVE
        if (self.state is _ACTIVE and last is not None
                and now - last > self.timeout):
            self.state = WatchdogState.TIMED_OUT
            self.trips += 1
            return True
        return False

    def silence(self, now: float) -> float | None:
        """Seconds since the last sample, None before the first."""
        return None if self.last_sample is None else now - self.last_sample
