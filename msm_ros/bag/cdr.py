# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Vectorized decoding of Imu, WrenchStamped, Vector3Stamped and MagneticField from CDR bytes.

Fields are gathered straight out of one buffer (:class:`Packed`: a decompressed MCAP chunk and
each message's start and length), with no Python object per message; stamps in ns, vectors in
the messages' SI units. Layout and method: docs/recording-analysis.md (Inside the bag package).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import DTypeLike, NDArray

from msm_ros.bag.errors import UnknownSchemaError
from msm_ros.typing import Array
from msm_ros.units import NS_PER_S

__all__ = ['ImuSeries', 'WrenchSeries', 'VectorSeries', 'Packed', 'gather', 'decode_imu',
           'decode_wrench_stamped', 'decode_vector3_stamped', 'decode_magnetic_field',
           'JointSeries', 'decode_joint_state', 'decode_string', 'IMU_TYPE', 'WRENCH_TYPE',
           'VECTOR3_STAMPED_TYPE', 'MAGNETIC_FIELD_TYPE', 'JOINT_STATE_TYPE', 'STRING_TYPE',
           'BLOCK']

IMU_TYPE = 'sensor_msgs/msg/Imu'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
STRING_TYPE = 'std_msgs/msg/String'
#: The magnetorquer's dipole (A·m²) and the magnetometer's field (T): also a Header and
#: float64 fields only.
VECTOR3_STAMPED_TYPE = 'geometry_msgs/msg/Vector3Stamped'
MAGNETIC_FIELD_TYPE = 'sensor_msgs/msg/MagneticField'
#: The allocator's joint_commands (``effort`` = the commands): variable length, parsed per
#: message (:func:`decode_joint_state`).
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
#: Messages decoded per block.
BLOCK = 1 << 16
_HEAD = 4 + 12  # encapsulation + sec, nanosec, string length
# Encapsulation identifiers: CDR_BE / PL_CDR_BE are 0x0000 / 0x0002, CDR_LE / PL_CDR_LE
# 0x0001 / 0x0003; byte 1 bit 0 is the endianness.
_LITTLE = 1

Index = NDArray[np.int64]


@dataclass(frozen=True)
class ImuSeries:
    """N decoded Imu messages.

    Stamps (ns), orientation (N, 4) as x, y, z, w, angular velocity (N, 3) rad/s and linear
    acceleration (N, 3) m/s², plus their distinct frame_ids.
    """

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


@dataclass(frozen=True)
class VectorSeries:
    """N stamped 3-vectors.

    Stamps (ns) and ``vector`` (N, 3), in the message's units (Vector3Stamped: as published, e.g. a
    dipole in A·m²; MagneticField: T).
    """

    stamp_ns: NDArray[np.int64]
    vector: Array
    frame_ids: tuple[str, ...]


@dataclass(frozen=True)
class JointSeries:
    """N JointState messages of the same joints.

    Stamps (ns), the joint ``names`` and ``effort`` (N, joints), in the joints' command units,
    and ``velocity`` (N, joints; NaN in a message without one per joint, as the allocator's
    ``joint_commands``).
    """

    stamp_ns: NDArray[np.int64]
    names: tuple[str, ...]
    effort: Array
    frame_ids: tuple[str, ...]
    velocity: Array


@dataclass(frozen=True)
class Packed:
    """Serialized messages in one buffer: message k is ``buffer[start[k]:start[k] + length[k]]``.

    ``first`` is the index of message 0 in its topic, for error messages.
    """

    buffer: bytes
    start: Index
    length: Index
    first: int = 0

    @classmethod
    def of(cls, payloads: Sequence[bytes], first: int = 0) -> Packed:
        """Separate payloads joined into one buffer."""
        length = np.fromiter(map(len, payloads), dtype=np.int64, count=len(payloads))
        start = np.zeros_like(length)
        np.cumsum(length[:-1], out=start[1:])
        return cls(b''.join(payloads), start, length, first)


def gather(buffer: bytes, at: Index, dtype: DTypeLike, *,
           columns: int | Sequence[int] = 1) -> NDArray[Any]:
    """Values of ``dtype`` at each byte offset ``at`` of ``buffer``, as a 2-D array.

    The ``columns`` (a count n: 0…n-1, or a list) are values after each offset; the result is
    (len(at), len(columns)), read through one view of ``buffer`` per phase ``at % itemsize``.
    """
    dtype = np.dtype(dtype)
    size = dtype.itemsize
    offsets = np.arange(columns) if isinstance(columns, int) else np.asarray(columns)
    out = np.empty((at.size, offsets.size), dtype)
    phase = at % size
    phases = np.flatnonzero(np.bincount(phase, minlength=size))
    for r in phases.tolist():
        view = np.frombuffer(buffer, dtype, (len(buffer) - r) // size, r)
        rows = slice(None) if phases.size == 1 else np.flatnonzero(phase == r)
        out[rows] = view[(at[rows] // size)[:, None] + offsets]
    return out


def _decode(payloads: Sequence[bytes] | Packed, doubles: int,
            fields: dict[str, tuple[int, int]], type_name: str
            ) -> tuple[NDArray[np.int64], dict[str, Array], tuple[str, ...]]:
    """Stamps, the float64 ``fields`` (name: first double, count) and distinct frame_ids."""
    packed = payloads if isinstance(payloads, Packed) else Packed.of(payloads)
    count = packed.start.size
    stamps = np.empty(count, dtype=np.int64)
    out = {name: np.empty((count, n)) for name, (_, n) in fields.items()}
    frames: set[str] = set()
    tail = 8 * doubles
    columns = [first + k for first, n in fields.values() for k in range(n)]
    for low in range(0, count, BLOCK):
        start, length = packed.start[low:low + BLOCK], packed.length[low:low + BLOCK]
        short = np.flatnonzero(length < _HEAD + 1 + tail)
        if short.size:
            raise UnknownSchemaError(
                f'{type_name}: message {packed.first + low + short[0]} has '
                f'{length[short[0]]} bytes, fewer than the {_HEAD + 1 + tail} of the type')
        little = (gather(packed.buffer, start + 1, np.uint8)[:, 0] & _LITTLE).astype(bool)
        for order, mask in (('<', little), ('>', ~little)):
            at = np.flatnonzero(mask)
            if at.size == 0:
                continue
            whole = at.size == start.size  # the usual case: one byte order, no selection
            begin = start if whole else start[at]
            end = begin + (length if whole else length[at])
            head = gather(packed.buffer, begin + 4, order + 'u4', columns=3)
            aligned = (12 + head[:, 2].astype(np.int64) + 7) // 8 * 8  # body end of frame_id
            bad = np.flatnonzero(begin + aligned + 4 + tail != end)
            if bad.size:
                raise UnknownSchemaError(
                    f'{type_name}: message {packed.first + low + at[bad[0]]} '
                    f'({end[bad[0]] - begin[bad[0]]} bytes) does not have the CDR layout '
                    'of the type')
            rows = slice(low, low + at.size) if whole else low + at
            stamps[rows] = head[:, 0].view(order + 'i4') * np.int64(NS_PER_S) + head[:, 1]
            values = gather(packed.buffer, end - tail, order + 'f8', columns=columns)
            done = 0
            for name, (_, n) in fields.items():
                out[name][rows] = values[:, done:done + n]
                done += n
            frames.update(_frame_ids(packed.buffer, begin + _HEAD, end - tail))
    return stamps, out, tuple(sorted(frames))


def _frame_ids(buffer: bytes, begin: Index, end: Index) -> set[str]:
    """The distinct NUL-terminated strings at buffer[begin:end] (padding included)."""
    names: set[str] = set()
    width = end - begin
    for w in np.unique(width).tolist():
        raw = gather(buffer, begin[width == w], np.uint8, columns=w)
        distinct = raw[:1] if (raw == raw[0]).all() else np.unique(raw.view(f'V{w}').ravel())
        for name in distinct:
            names.add(name.tobytes().split(b'\0', 1)[0].decode('utf-8', 'replace'))
    return names


def decode_imu(payloads: Sequence[bytes] | Packed) -> ImuSeries:
    """Decode serialized sensor_msgs/Imu messages (CDR, either byte order)."""
    # orientation 0:4, its covariance 4:13, angular velocity 13:16, covariance 16:25,
    # linear acceleration 25:28, covariance 28:37
    stamps, v, frames = _decode(payloads, 37, {'q': (0, 4), 'w': (13, 3), 'a': (25, 3)},
                                IMU_TYPE)
    return ImuSeries(stamps, v['q'], v['w'], v['a'], frames)


def decode_wrench_stamped(payloads: Sequence[bytes] | Packed) -> WrenchSeries:
    """Decode serialized geometry_msgs/WrenchStamped messages (CDR, either byte order)."""
    stamps, v, frames = _decode(payloads, 6, {'f': (0, 3), 't': (3, 3)}, WRENCH_TYPE)
    return WrenchSeries(stamps, v['f'], v['t'], frames)


def decode_vector3_stamped(payloads: Sequence[bytes] | Packed) -> VectorSeries:
    """Decode serialized geometry_msgs/Vector3Stamped messages (CDR, either byte order)."""
    stamps, v, frames = _decode(payloads, 3, {'v': (0, 3)}, VECTOR3_STAMPED_TYPE)
    return VectorSeries(stamps, v['v'], frames)


def decode_magnetic_field(payloads: Sequence[bytes] | Packed) -> VectorSeries:
    """Decode serialized sensor_msgs/MagneticField messages (the field).

    The covariance, 9 doubles after it, is skipped).
    """
    stamps, v, frames = _decode(payloads, 12, {'b': (0, 3)}, MAGNETIC_FIELD_TYPE)
    return VectorSeries(stamps, v['b'], frames)


class _Cursor:
    """Sequential XCDR1 reads from one message body (alignment relative to the body)."""

    def __init__(self, message: bytes, type_name: str) -> None:
        if len(message) < _HEAD:
            raise UnknownSchemaError(f'{type_name}: {len(message)} bytes, fewer than {_HEAD}')
        self.body, self.at, self.type_name = memoryview(message)[4:], 0, type_name
        self.order = '<' if message[1] & _LITTLE else '>'

    def read(self, code: str, size: int, count: int = 1) -> tuple[Any, ...]:
        self.at = (self.at + size - 1) // size * size if count else self.at
        end = self.at + size * count
        if end > len(self.body):
            raise UnknownSchemaError(f'{self.type_name}: a message ends inside a field')
        values = struct.unpack_from(f'{self.order}{count}{code}', self.body, self.at)
        self.at = end
        return values

    def string(self) -> str:
        (size,) = self.read('I', 4)
        if size < 1 or self.at + size > len(self.body):
            raise UnknownSchemaError(f'{self.type_name}: a string of {size} bytes does not fit')
        text = bytes(self.body[self.at:self.at + size - 1]).decode('utf-8', 'replace')
        self.at += size
        return text


def decode_joint_state(payloads: Sequence[bytes] | Packed) -> JointSeries:
    """Decode serialized sensor_msgs/JointState messages: stamp, names and efforts.

    Raises:
        UnknownSchemaError: a message that does not parse as JointState, or whose names
            differ from the first message's (another joint set on the same topic).
    """
    packed = payloads if isinstance(payloads, Packed) else Packed.of(payloads)
    stamps: list[int] = []
    efforts: list[tuple[float, ...]] = []
    velocities: list[tuple[float, ...]] = []
    frames: set[str] = set()
    names: tuple[str, ...] | None = None
    for start, length in zip(packed.start.tolist(), packed.length.tolist(), strict=True):
        cursor = _Cursor(packed.buffer[start:start + length], JOINT_STATE_TYPE)
        sec, nanosec = cursor.read('i', 4)[0], cursor.read('I', 4)[0]
        frames.add(cursor.string())
        (count,) = cursor.read('I', 4)
        these = tuple(cursor.string() for _ in range(count))
        (n,) = cursor.read('I', 4)
        cursor.read('d', 8, n)  # position
        (n,) = cursor.read('I', 4)
        velocity = cursor.read('d', 8, n)
        (n,) = cursor.read('I', 4)
        effort = cursor.read('d', 8, n)
        if names is None:
            names = these
        if these != names or n != len(names):
            raise UnknownSchemaError(f'{JOINT_STATE_TYPE}: message {packed.first + len(stamps)}'
                                     f' has joints {list(these)} and {n} efforts, not the '
                                     f'{list(names)} of the first')
        stamps.append(sec * NS_PER_S + nanosec)
        efforts.append(effort)
        velocities.append(velocity if len(velocity) == n else (math.nan,) * n)
    shape = (len(stamps), len(names or ()))
    return JointSeries(np.array(stamps, dtype=np.int64), names or (),
                       np.array(efforts, dtype=float).reshape(shape), tuple(sorted(frames)),
                       np.array(velocities, dtype=float).reshape(shape))


def decode_string(payload: bytes) -> str:
    """The ``data`` of one serialized std_msgs/String (CDR, either byte order)."""
    if len(payload) < 8:
        raise UnknownSchemaError(f'{STRING_TYPE}: {len(payload)} bytes, fewer than 8')
    order = '<' if payload[1] & _LITTLE else '>'
    size = int(np.frombuffer(payload, order + 'u4', 1, 4)[0])
    if size < 1 or 8 + size > len(payload):
        raise UnknownSchemaError(f'{STRING_TYPE}: a string of {size} bytes does not fit '
                                 f'in {len(payload)}')
    return payload[8:8 + size - 1].decode('utf-8', 'replace')
