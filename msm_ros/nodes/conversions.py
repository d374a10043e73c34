"""Conversions between ROS messages and vectors (SI units, REP-103 axes) and stamps (ns)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3, WrenchStamped
from sensor_msgs.msg import Imu

from msm_ros.units import NS_PER_S

__all__ = ['to_vector3', 'stamp_from_ns', 'set_stamp', 'stamp_to_ns', 'imu_sample',
           'set_wrench', 'imu_message', 'set_imu']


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


# -- the controller's per sample conversions (a raw-bytes CDR path may replace them) ------
def imu_sample(msg: Imu) -> tuple[int, str, tuple[float, float, float]]:
    """(stamp in ns, frame_id, ω in rad/s) of a sensor_msgs/Imu."""
    stamp, w = msg.header.stamp, msg.angular_velocity
    return stamp.sec * NS_PER_S + stamp.nanosec, msg.header.frame_id, (w.x, w.y, w.z)


def set_wrench(out: WrenchStamped, stamp: Time, torque: tuple[float, float, float]) -> None:
    """Restamp ``out`` with ``stamp`` and set its torque, N·m (force stays as it is)."""
    out.header.stamp = stamp
    t = out.wrench.torque
    t.x, t.y, t.z = torque


# -- the simulator's --------------------------------------------------------------------
def imu_message(frame_id: str, angular_velocity_variance: float) -> Imu:
    """An Imu to restamp per sample: REP-145 / Imu.msg, no linear acceleration (element 0 =
    -1), exact orientation (covariance zero), the gyro noise variance on ω, (rad/s)²."""
    msg = Imu()
    msg.header.frame_id = frame_id
    msg.linear_acceleration_covariance[0] = -1.0
    for i in (0, 4, 8):
        msg.angular_velocity_covariance[i] = angular_velocity_variance
    return msg


def set_imu(msg: Imu, stamp_ns: int, omega, quaternion) -> None:
    """Restamp ``msg`` in place with ω (rad/s) and the orientation quaternion x, y, z, w."""
    set_stamp(msg.header.stamp, stamp_ns)
    q, w = msg.orientation, msg.angular_velocity
    q.x, q.y, q.z, q.w = quaternion
    w.x, w.y, w.z = omega
