"""Vectorized decoding of sensor_msgs/Imu and geometry_msgs/WrenchStamped from CDR bytes.

Both types are a std_msgs/Header followed by float64 fields only. In XCDR1 (what rmw
writes, a 4-byte encapsulation header first) the body is: ``stamp.sec`` int32 at body
offset 0, ``stamp.nanosec`` uint32 at 4, ``frame_id`` as a uint32 length (NUL included) at
8 and its bytes at 12, then the float64 fields, aligned to 8 in the body. The frame_id
makes the length vary between messages, but the doubles always fill the last
8·n bytes, so messages are grouped by total length: each group is one (m, length) byte
matrix whose column slices are the fields. No Python object is made per message; only
the fields used are copied out (covariances are skipped).
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import itemgetter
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


def _rows(payloads: Sequence[bytes], index: NDArray[np.int64], length: int) -> NDArray:
    """The payloads at ``index`` (all ``length`` bytes) as one (n, length) uint8 matrix."""
    picked = payloads if index.size == len(payloads) else (
        itemgetter(*index.tolist())(payloads) if index.size > 1 else [payloads[index[0]]])
    return np.frombuffer(b''.join(picked), dtype=np.uint8).reshape(index.size, length)


def _decode(payloads: Sequence[bytes], doubles: int, fields: dict[str, tuple[int, int]],
            type_name: str) -> tuple[NDArray[np.int64], dict[str, Array], tuple[str, ...]]:
    """Stamps, the float64 ``fields`` (name: first double, count) and distinct frame_ids."""
    count = len(payloads)
    stamps = np.empty(count, dtype=np.int64)
    out = {name: np.empty((count, n)) for name, (_, n) in fields.items()}
    frames: set[str] = set()
    lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=count)
    tail = 8 * doubles
    for length in np.unique(lengths).tolist():
        index = np.flatnonzero(lengths == length)
        if length < _HEAD + 1 + tail:
            raise UnknownSchemaError(f'{type_name}: message {index[0]} has {length} bytes, '
                                     f'fewer than the {_HEAD + 1 + tail} of the type')
        rows = _rows(payloads, index, length)
        little = (rows[:, 1] & _LITTLE).astype(bool)
        for order, mask in (('<', little), ('>', ~little)):
            if not mask.any():
                continue
            part = rows if mask.all() else rows[mask]
            at = index if mask.all() else index[mask]
            head = np.ascontiguousarray(part[:, 4:_HEAD]).view(order + 'u4')
            aligned = (12 + head[:, 2].astype(np.int64) + 7) // 8 * 8  # body end of frame_id
            if np.any(aligned + 4 + tail != length):
                bad = at[np.flatnonzero(aligned + 4 + tail != length)[0]]
                raise UnknownSchemaError(f'{type_name}: message {bad} ({length} bytes) does '
                                         'not have the CDR layout of the type')
            stamps[at] = head[:, 0].view(order + 'i4') * np.int64(_NS) + head[:, 1]
            for name, (first, n) in fields.items():
                offset = length - tail + 8 * first
                out[name][at] = np.ascontiguousarray(
                    part[:, offset:offset + 8 * n]).view(order + 'f8')
            names = np.ascontiguousarray(part[:, _HEAD:length - tail])
            for raw in np.unique(names.view(f'V{names.shape[1]}').ravel()):
                frames.add(raw.tobytes().split(b'\0', 1)[0].decode('utf-8', 'replace'))
    return stamps, out, tuple(sorted(frames))


def decode_imu(payloads: Sequence[bytes]) -> ImuSeries:
    """Decode serialized sensor_msgs/Imu messages (CDR, either byte order)."""
    # orientation 0:4, its covariance 4:13, angular velocity 13:16, covariance 16:25,
    # linear acceleration 25:28, covariance 28:37
    stamps, v, frames = _decode(payloads, 37, {'q': (0, 4), 'w': (13, 3), 'a': (25, 3)},
                                IMU_TYPE)
    return ImuSeries(stamps, v['q'], v['w'], v['a'], frames)


def decode_wrench_stamped(payloads: Sequence[bytes]) -> WrenchSeries:
    """Decode serialized geometry_msgs/WrenchStamped messages (CDR, either byte order)."""
    stamps, v, frames = _decode(payloads, 6, {'f': (0, 3), 't': (3, 3)}, WRENCH_TYPE)
    return WrenchSeries(stamps, v['f'], v['t'], frames)
