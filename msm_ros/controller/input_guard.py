# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Validation of IMU samples and the IMU watchdog of the controller (pure, no rclpy).

A sample the controller cannot trust must not produce a torque: :class:`SampleGuard`
names the cause (:class:`Rejection`) and counts it. :class:`Watchdog` notices a silent IMU
so the actuator is zeroed once instead of holding the last torque forever.
Stamps are integer nanoseconds; ω is rad/s in the sensor frame.
"""

from __future__ import annotations

import enum
import math
import sys
from collections import Counter

__all__ = ['Rejection', 'SampleGuard']


class Rejection(str, enum.Enum):
    """Why a sample was rejected (the values are the diagnostics keys)."""

    NON_FINITE = 'non_finite'
    ABSURD_RATE = 'absurd_rate'
    ZERO_STAMP = 'zero_stamp'
    DUPLICATE_STAMP = 'duplicate_stamp'
    OUT_OF_ORDER = 'out_of_order'
    WRONG_FRAME = 'wrong_frame'
    MALFORMED = 'malformed'  # bytes that are not the CDR of an Imu (counted by the node)


class SampleGuard:
    """Accepts a sample only if its frame, stamp and ω are plausible.

    Args:
        frame_id: the expected ``header.frame_id``; empty accepts any.
        max_angular_rate: largest plausible |ω| component, rad/s.

    Stamps must increase within a stream. Stamp 0 is accepted only as the first sample of a
    stream (:meth:`restart`): simulated time starts there, and a lockstep simulator's first
    sample is stamped 0; later, 0 means a driver that stopped stamping.
    """

    def __init__(self, frame_id: str, max_angular_rate: float) -> None:
        self.frame_id = frame_id
        self.max_angular_rate = max_angular_rate
        self.last_stamp: int | None = None
        self.counts: Counter[Rejection] = Counter()
        self.accepted = 0

    @property
    def max_angular_rate(self) -> float:
        """Largest plausible |ω| component, rad/s."""
        return self._limit

    @max_angular_rate.setter
    def max_angular_rate(self, limit: float) -> None:
        self._limit = limit
        self._bound = min(limit, sys.float_info.max)  # finite: ±inf fails the quick test

    def check(self, stamp: int, frame_id: str, x: float, y: float, z: float) -> Rejection | None:
        """Classify one sample; an accepted one becomes the newest stamp."""
        # one function, no helper call: this runs for every sample. A plausible sample passes
        # the first test (NaN fails every comparison); any other is classified below.
        last, bound = self.last_stamp, self._bound
        if (-bound <= x <= bound and -bound <= y <= bound and -bound <= z <= bound
                and (frame_id == self.frame_id or not self.frame_id)
                and (last is None or (stamp > last and stamp != 0))):
            self.last_stamp = stamp
            self.accepted += 1
            return None
        cause, limit = None, self._limit
        if self.frame_id and frame_id != self.frame_id:
            cause = Rejection.WRONG_FRAME
        elif not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            cause = Rejection.NON_FINITE
        elif abs(x) > limit or abs(y) > limit or abs(z) > limit:
            cause = Rejection.ABSURD_RATE
        elif last is None:  # a stream's first sample: any stamp
            pass
        elif stamp == last:
            cause = Rejection.DUPLICATE_STAMP
        elif stamp == 0:
            cause = Rejection.ZERO_STAMP
        elif stamp < last:
            cause = Rejection.OUT_OF_ORDER
        if cause is None:
            self.last_stamp = stamp
            self.accepted += 1
        else:
            self.counts[cause] += 1
        return cause

    def restart(self) -> None:
        """Forget the stream's stamps (after a silence: a restarted driver or simulator)."""
        self.last_stamp = None
