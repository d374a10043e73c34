# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Conversions of ROS messages or their bytes to vectors (SI, REP-103) and stamps (ns).

The per-sample path of the nodes is on bytes (:mod:`msm_ros.nodes.wire`); the message-object
helpers serve tests and tools.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from msm_ros.nodes.wire import ImuEncoder, MagneticFieldEncoder
from msm_ros.units import NS_PER_S

__all__ = ['to_vector3', 'stamp_from_ns', 'set_stamp', 'stamp_to_ns', 'imu_encoder',
           'magnetic_field_encoder', 'NO_LINEAR_ACCELERATION', 'qos_profile', 'diagnostic_array']

#: REP-145 / Imu.msg: element 0 = −1 marks a quantity not reported (linear acceleration).
NO_LINEAR_ACCELERATION = (-1.0,) + (0.0,) * 8


def to_vector3(values: np.ndarray, out: Vector3 | None = None) -> Vector3:
    """Fill ``out`` (a new Vector3 if None) with the first three ``values``."""
    out = Vector3() if out is None else out
    out.x, out.y, out.z = float(values[0]), float(values[1]), float(values[2])
    return out


def stamp_from_ns(nanoseconds: int) -> Time:
    """A builtin_interfaces/Time of ``nanoseconds``."""
    return Time(sec=nanoseconds // NS_PER_S, nanosec=nanoseconds % NS_PER_S)


def set_stamp(stamp: Time, nanoseconds: int) -> None:
    """Restamp a message's Time in place: per sample, cheaper than building a new Time."""
    stamp.sec, stamp.nanosec = divmod(nanoseconds, NS_PER_S)


def stamp_to_ns(stamp: Time) -> int:
    """Nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def imu_encoder(frame_id: str, angular_velocity_variance: float) -> ImuEncoder:
    """The simulator's Imu as bytes (:class:`~msm_ros.nodes.wire.ImuEncoder`).

    No linear acceleration (REP-145, covariance element 0 = −1), exact orientation (covariance
    zero), the gyro noise variance on the diagonal of the ω covariance, (rad/s)².
    """
    return ImuEncoder(frame_id, angular_velocity_covariance=_diagonal(angular_velocity_variance),
                      linear_acceleration_covariance=NO_LINEAR_ACCELERATION)


def magnetic_field_encoder(frame_id: str, variance: float) -> MagneticFieldEncoder:
    """The simulator's MagneticField as bytes (:class:`~msm_ros.nodes.wire.MagneticFieldEncoder`).

    The magnetometer noise variance on the diagonal of the covariance, T².
    """
    return MagneticFieldEncoder(frame_id, covariance=_diagonal(variance))


def _diagonal(variance: float) -> tuple[float, ...]:
    """A 3×3 covariance, row-major, with ``variance`` on the diagonal."""
    v = float(variance)
    return (v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v)


def qos_profile(reliability: str, depth: int) -> QoSProfile:
    """Keep-last ``depth`` QoS of a ``*_qos_reliability`` parameter.

    ('reliable' or 'best_effort').
    """
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliability == 'reliable'
                      else ReliabilityPolicy.BEST_EFFORT)


def diagnostic_array(name: str, level: int, message: str, values: Iterable[tuple[str, str]],
                     *, hardware_id: str, stamp: Time) -> DiagnosticArray:
    """One ``/diagnostics`` report.

    A single status of ``level`` (0 OK … 3 STALE) with ``values`` as key/value pairs.
    """
    status = DiagnosticStatus(level=bytes([int(level)]), name=name, message=message,
                              hardware_id=hardware_id,
                              values=[KeyValue(key=key, value=value) for key, value in values])
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
