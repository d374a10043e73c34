# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Time as ROS stamps carry it: integer nanoseconds (builtin_interfaces/Time = sec, nanosec)."""

from __future__ import annotations

__all__ = ['NS_PER_S', 'seconds_to_ns', 'ns_to_seconds', 'split_ns']

#: Nanoseconds per second.
NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    """``seconds`` (s) as the nearest whole nanosecond."""
    return int(round(seconds * NS_PER_S))


def ns_to_seconds(nanoseconds: int) -> float:
    """Nanoseconds as seconds (float)."""
    return nanoseconds / NS_PER_S


def split_ns(nanoseconds: int) -> tuple[int, int]:
    """(sec, nanosec) of a stamp, nanosec in [0, 1e9)."""
    return divmod(int(nanoseconds), NS_PER_S)
