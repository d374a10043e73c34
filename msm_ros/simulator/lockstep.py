# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's lockstep protocol (pure, no rclpy; times passed in, no clock inside).

Each control period the simulator sends one IMU sample stamped with the sim time (ns) and
steps only when the wrench carrying that stamp comes back. Until the first answer it
re-sends that first sample every :attr:`Lockstep.poll_period` s (the handshake: start-up
order and DDS discovery do not matter, and a controller that already answered recognises
the re-send); a reply with another stamp, or one that comes when none is awaited, is
stale (counted, ignored); after ``timeout`` s without the awaited reply the simulator
steps with zero torque, counted as missed.
"""

from __future__ import annotations

import enum

from msm_ros.servo.core import LOG_PERIOD

__all__ = ['Lockstep', 'Poll', 'HANDSHAKE_PERIOD']

#: s between two re-sends of the first sample at most.
HANDSHAKE_PERIOD = 0.1
#: s between two "waiting for a controller" log lines.


class Poll(str, enum.Enum):
    """What a poll of the protocol asks the simulator to do."""

    NOTHING = 'nothing'
    RESEND = 'resend'            # handshake: publish the first sample again
    RESEND_AND_LOG = 'resend_and_log'  # the same, and log that no controller answers yet
    TIMEOUT = 'timeout'          # no reply within the timeout: step with zero torque


class Lockstep:
    """One sample out at a time; times are seconds of a monotonic clock.

    Attributes:
        timeout: s to wait for a reply once the handshake is done.
        awaited: the stamp (ns) of the sample whose wrench is awaited, None when none is.
        answered: True once a reply has been taken (the handshake is over).
        missed, stale: replies that did not come in time / that came for no awaited sample.
    """

    def __init__(self, timeout: float, *, now: float) -> None:
        self.timeout = timeout
        self.awaited: int | None = None
        self.answered = False
        self.missed = 0
        self.stale = 0
        self._sent_at = now
        self._last_wait_log = now

    @property
    def poll_period(self) -> float:
        """How often :meth:`poll` must run, s: min(:data:`HANDSHAKE_PERIOD`, timeout/4)."""
        return min(HANDSHAKE_PERIOD, self.timeout / 4.0)

    def sent(self, stamp_ns: int, now: float) -> None:
        """A new sample stamped ``stamp_ns`` went out at ``now``: its reply is awaited."""
        self.awaited = stamp_ns
        self._sent_at = now

    def resent(self, now: float) -> None:
        """The awaited sample went out again at ``now`` (handshake)."""
        self._sent_at = now

    def reply(self, stamp_ns: int) -> bool:
        """A valid wrench stamped ``stamp_ns`` came: True → step with its torque now."""
        if self.awaited is None or stamp_ns != self.awaited:
            self.stale += 1
            return False
        self.awaited = None
        self.answered = True
        return True

    def poll(self, now: float) -> Poll:
        """Re-send during the handshake, time out afterwards (then nothing is awaited)."""
        if self.awaited is None:
            return Poll.NOTHING
        if not self.answered:
            if now - self._last_wait_log > LOG_PERIOD:
                self._last_wait_log = now
                return Poll.RESEND_AND_LOG
            return Poll.RESEND
        if now - self._sent_at > self.timeout:
            self.missed += 1
            self.awaited = None
            return Poll.TIMEOUT
        return Poll.NOTHING

    def stop(self) -> None:
        """The run is over: nothing is awaited any more (later replies are stale)."""
        self.awaited = None
