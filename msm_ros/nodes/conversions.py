"""Conversions between ROS messages and vectors (SI units, REP-103 axes) and stamps (ns)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3
from msm_ros.units import NS_PER_S

__all__ = ['to_vector3', 'stamp_from_ns', 'set_stamp', 'stamp_to_ns']



def to_vector3(values: np.ndarray, out: Vector3 | None = None) -> Vector3:
    out = Vector3() if out is None else out
    out.x, out.y, out.z = float(values[0]), float(values[1]), float(values[2])
    return out


def stamp_from_ns(nanoseconds: int) -> Time:
    return Time(sec=nanoseconds // NS_PER_S, nanosec=nanoseconds % NS_PER_S)


def set_stamp(stamp: Time, nanoseconds: int) -> None:
    """Restamp a message's Time in place: per sample, cheaper than building a new Time."""
    stamp.sec, stamp.nanosec = divmod(nanoseconds, NS_PER_S)


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec
