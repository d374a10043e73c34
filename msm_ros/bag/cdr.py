"""Vectorized decoding of sensor_msgs/Imu and geometry_msgs/WrenchStamped from CDR bytes.

Both types are a std_msgs/Header followed by float64 fields only. In XCDR1 (what rmw
writes, a 4-byte encapsulation header first) the body is: ``stamp.sec`` int32 at body
offset 0, ``stamp.nanosec`` uint32 at 4, ``frame_id`` as a uint32 length (NUL included) at
8 and its bytes at 12, then the float64 fields, aligned to 8 in the body. The frame_id
makes the length vary between messages, but the doubles always fill the last
8·n bytes, so messages are grouped by total length: each group is one (m, length) byte
matrix whose column slices are the fields. No Python object is made per message.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from msm_ros.bag.errors import UnknownSchemaError

__all__ = ['ImuSeries', 'WrenchSeries', 'decode_imu', 'decode_wrench_stamped', 'IMU_TYPE',
           'WRENCH_TYPE']

IMU_TYPE = 'sensor_msgs/msg/Imu'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
_NS = 1_000_000_000
_HEAD = 4 + 12  # encapsulation + sec, nanosec, string length
# Encapsulation identifiers: CDR_BE / PL_CDR_BE are 0x0000 / 0x0002, CDR_LE / PL_CDR_LE
# 0x0001 / 0x0003; byte 1 bit 0 is the endianness.
_LITTLE = 1

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ImuSeries:
    """N Imu messages: stamps (ns), orientation (N, 4) as x, y, z, w, angular velocity
    (N, 3) rad/s and linear acceleration (N, 3) m/s², plus their distinct frame_ids."""

    stamp_ns: NDArray[np.int64]
    orientation: Array
    angular_velocity: Array
    linear_acceleration: Array
    frame_ids: tuple[str, ...]


@dataclass(frozen=True)
class WrenchSeries:
    """N WrenchStamped messages: stamps (ns), force (N, 3) N and torque (N, 3) N·m."""

    stamp_ns: NDArray[np.int64]
    force: Array
    torque: Array
    frame_ids: tuple[str, ...]


def _decode(payloads: Sequence[bytes], doubles: int, type_name: str
            ) -> tuple[NDArray[np.int64], Array, tuple[str, ...]]:
    """Stamps, the (N, doubles) float64 block and the distinct frame_ids."""
    count = len(payloads)
    stamps = np.empty(count, dtype=np.int64)
    values = np.empty((count, doubles))
    frames: set[str] = set()
    if count == 0:
        return stamps, values, ()
    lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=count)
    endian = np.frombuffer(b''.join(p[1:2] for p in payloads), dtype=np.uint8) & _LITTLE
    keys = lengths * 2 + endian
    tail = 8 * doubles
    for key in np.unique(keys):
        index = np.flatnonzero(keys == key)
        length, little = int(key) // 2, int(key) % 2
        order = '<' if little else '>'
        if length < _HEAD + 1 + tail:
            raise UnknownSchemaError(f'{type_name}: message {index[0]} has {length} bytes, '
                                     f'fewer than the {_HEAD + 1 + tail} of the type')
        rows = np.frombuffer(b''.join([payloads[i] for i in index.tolist()]),
                             dtype=np.uint8).reshape(index.size, length)
        head = rows[:, 4:_HEAD].copy().view(order + 'u4')
        string_length = head[:, 2].astype(np.int64)
        body_end = 12 + string_length  # body offset just after the string
        aligned = (body_end + 7) // 8 * 8
        if np.any(aligned + 4 + tail != length):
            bad = index[np.flatnonzero(aligned + 4 + tail != length)[0]]
            raise UnknownSchemaError(f'{type_name}: message {bad} ({length} bytes) does not '
                                     'have the CDR layout of the type')
        stamps[index] = head[:, 0].view(order + 'i4').astype(np.int64) * _NS + head[:, 1]
        values[index] = rows[:, length - tail:].copy().view(order + 'f8')
        names = rows[:, _HEAD:length - tail]
        for row in np.unique(names, axis=0):
            frames.add(row.tobytes().split(b'\0', 1)[0].decode('utf-8', 'replace'))
    return stamps, values, tuple(sorted(frames))


def decode_imu(payloads: Sequence[bytes]) -> ImuSeries:
    """Decode serialized sensor_msgs/Imu messages (CDR, either byte order)."""
    stamps, v, frames = _decode(payloads, 37, IMU_TYPE)
    # orientation 0:4, its covariance 4:13, angular velocity 13:16, covariance 16:25,
    # linear acceleration 25:28, covariance 28:37
    return ImuSeries(stamps, v[:, 0:4], v[:, 13:16], v[:, 25:28], frames)


def decode_wrench_stamped(payloads: Sequence[bytes]) -> WrenchSeries:
    """Decode serialized geometry_msgs/WrenchStamped messages (CDR, either byte order)."""
    stamps, v, frames = _decode(payloads, 6, WRENCH_TYPE)
    return WrenchSeries(stamps, v[:, 0:3], v[:, 3:6], frames)
