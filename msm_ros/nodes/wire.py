# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes' wire path: messages as the serialized CDR bytes rmw carries, no message objects.

Codecs for sensor_msgs/Imu, geometry_msgs/WrenchStamped, rosgraph_msgs/Clock and the actuation's
Float64MultiArray, JointState, MagneticField and Vector3Stamped, one precompiled
:class:`struct.Struct` call each (stamps in ns, SI units, either byte order read); for
``raw=True`` subscriptions and ``publish`` of bytes. Pure: no rclpy. The layout:
docs/performance.md (Inside the shells).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from msm_ros.errors import MsmError
from msm_ros.units import NS_PER_S

__all__ = ['WireError', 'ImuDecoder', 'WrenchDecoder', 'MagneticFieldDecoder',
           'Vector3StampedDecoder', 'JointStateDecoder', 'ImuEncoder', 'WrenchEncoder',
           'MagneticFieldEncoder', 'Vector3StampedEncoder', 'JointCommandsEncoder',
           'encode_clock', 'CDR_LE', 'IMU_DOUBLES', 'WRENCH_DOUBLES']

#: Encapsulation header of little-endian plain CDR (XCDR1), as Fast DDS writes it on x86.
CDR_LE = b'\x00\x01\x00\x00'
#: float64 fields of sensor_msgs/Imu and of geometry_msgs/WrenchStamped after the header.
IMU_DOUBLES = 37
WRENCH_DOUBLES = 6
_HEADER_END = 4 + 12  # encapsulation + sec, nanosec, frame_id length
_FRAME_CACHE = 64  # distinct frame_ids a decoder keeps decoded
_CLOCK = struct.Struct('<4siI')
_INT32 = range(-2 ** 31, 2 ** 31)
_ZERO3 = (0.0, 0.0, 0.0)


class WireError(MsmError, ValueError):
    """Bytes that are not the expected CDR, or a value that cannot be serialized.

    Such a value is a stamp outside int32 seconds or a frame_id with a NUL.
    """


def _aligned(frame_length: int) -> int:
    """Offset of the first float64 after a frame_id of ``frame_length`` bytes.

    The offset counts from the message start; ``frame_length`` includes the NUL.
    """
    return 4 + (12 + frame_length + 7) // 8 * 8


def _split(stamp_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of a stamp in ns; :class:`WireError` when Time cannot hold it."""
    if not isinstance(stamp_ns, int):
        raise WireError(f'stamp must be an int of ns, got {stamp_ns!r}')
    sec, nanosec = divmod(stamp_ns, NS_PER_S)
    if sec not in _INT32:
        raise WireError(f'stamp {stamp_ns} ns is outside the int32 seconds of '
                        'builtin_interfaces/Time')
    return sec, nanosec


def _frame_block(frame_id: str) -> bytes:
    """frame_id's CDR string (little endian length, bytes, NUL) and its padding to 8."""
    if not isinstance(frame_id, str) or '\0' in frame_id:
        raise WireError(f'frame_id must be a string without NUL, got {frame_id!r}')
    try:
        name = frame_id.encode('utf-8') + b'\0'
    except UnicodeEncodeError:  # a lone surrogate: no UTF-8 string, no ROS string
        raise WireError(f'frame_id {frame_id!r} has no UTF-8 encoding') from None
    block = struct.pack('<I', len(name)) + name  # from message offset 12 to the doubles
    return block + bytes(_aligned(len(name)) - 12 - len(block))


def _string(text: str, what: str) -> bytes:
    """A CDR string: little-endian uint32 length (NUL included), UTF-8 bytes, NUL."""
    if not isinstance(text, str) or '\0' in text:
        raise WireError(f'{what} must be a string without NUL, got {text!r}')
    try:
        name = text.encode('utf-8') + b'\0'
    except UnicodeEncodeError:
        raise WireError(f'{what} {text!r} has no UTF-8 encoding') from None
    return struct.pack('<I', len(name)) + name


def _doubles(values: Sequence[float] | None, count: int, what: str) -> tuple[float, ...]:
    values = (0.0,) * count if values is None else tuple(float(v) for v in values)
    if len(values) != count:
        raise WireError(f'{what} needs {count} values, got {len(values)}: {list(values)}')
    return values


class _Decoder:
    """Stamp, frame_id and three consecutive doubles of a Header-led type.

    The doubles start at index ``first`` of the ``doubles`` float64 fields after the header;
    either byte order.
    """

    type_name = ''
    doubles = 0
    first = 0

    def __init__(self) -> None:
        self._frames: dict[bytes, str] = {}
        self._tail = 8 * self.doubles
        self._at = 8 * self.first
        self._orders = {1: (struct.Struct('<iII'), struct.Struct('<3d')),
                        0: (struct.Struct('>iII'), struct.Struct('>3d'))}

    def decode(self, raw: bytes) -> tuple[int, str, float, float, float]:
        """(stamp ns, frame_id, x, y, z) of one serialized message.

        :class:`WireError` when ``raw`` is not that type's CDR.
        """
        try:  # byte 0 is 0 for plain CDR, byte 1 bit 0 the byte order (1: little endian)
            head, vector = self._orders[raw[1] + 256 * raw[0]]
            sec, nanosec, length = head.unpack_from(raw, 4)
        except (KeyError, IndexError, struct.error):
            raise WireError(f'{self.type_name}: not plain CDR (encapsulation '
                            f'{bytes(raw[:4]).hex()}, {len(raw)} bytes)') from None
        base = _aligned(length)
        if length < 1 or len(raw) != base + self._tail or raw[_HEADER_END + length - 1]:
            raise WireError(f'{self.type_name}: {len(raw)} bytes with a frame_id of {length} '
                            f'bytes do not have the CDR layout of the type '
                            f'({_aligned(max(length, 1)) + self._tail} bytes)')
        name = raw[_HEADER_END:_HEADER_END + length - 1]
        frame = self._frames.get(name)
        if frame is None:
            frame = self._remember(name)
        x, y, z = vector.unpack_from(raw, base + self._at)
        return sec * NS_PER_S + nanosec, frame, x, y, z

    def _remember(self, name: bytes) -> str:
        try:
            frame = name.decode('utf-8')
        except UnicodeDecodeError:
            raise WireError(f'{self.type_name}: frame_id {name!r} is not UTF-8') from None
        if len(self._frames) >= _FRAME_CACHE:
            self._frames.clear()
        self._frames[name] = frame
        return frame


class ImuDecoder(_Decoder):
    """``decode(raw) -> (stamp_ns, frame_id, ωx, ωy, ωz)`` of a serialized sensor_msgs/Imu.

    The angular velocity in rad/s in the frame ``frame_id``; nothing else is read.
    """

    type_name = 'sensor_msgs/msg/Imu'
    doubles = IMU_DOUBLES
    first = 13


class WrenchDecoder(_Decoder):
    """Decoder of a serialized geometry_msgs/WrenchStamped.

    ``decode(raw) -> (stamp_ns, frame_id, τx, τy, τz)`` of a serialized geometry_msgs/WrenchStamped:
    the torque in N·m in the frame ``frame_id`` (force unread).
    """

    type_name = 'geometry_msgs/msg/WrenchStamped'
    doubles = WRENCH_DOUBLES
    first = 3


class MagneticFieldDecoder(_Decoder):
    """Decoder of a serialized sensor_msgs/MagneticField.

    ``decode(raw) -> (stamp_ns, frame_id, Bx, By, Bz)`` of a serialized sensor_msgs/MagneticField:
    the field in T in the frame ``frame_id`` (covariance unread).
    """

    type_name = 'sensor_msgs/msg/MagneticField'
    doubles = 12
    first = 0


class Vector3StampedDecoder(_Decoder):
    """Decoder of a serialized geometry_msgs/Vector3Stamped.

    ``decode(raw) -> (stamp_ns, frame_id, x, y, z)`` of a serialized geometry_msgs/Vector3Stamped
    (the magnetorquer dipole: A·m² in the frame ``frame_id``).
    """

    type_name = 'geometry_msgs/msg/Vector3Stamped'
    doubles = 3
    first = 0


class JointStateDecoder:
    """Decoder of a serialized sensor_msgs/JointState.

    ``decode(raw) -> (stamp_ns, frame_id, names, efforts)`` of a serialized sensor_msgs/JointState
    (``joint_commands``): the joint names and their efforts (N·m); position and velocity are
    skipped. Either byte order; :class:`WireError` when ``raw`` is not that type's CDR (the layout
    is :class:`JointCommandsEncoder`'s; bytes after the efforts are ignored: rmw leaves some there).
    """

    type_name = 'sensor_msgs/msg/JointState'

    def decode(self, raw: bytes) -> tuple[int, str, tuple[str, ...], tuple[float, ...]]:
        """Decode ``raw`` into (stamp_ns, frame_id, names, efforts)."""
        try:
            order = {1: '<', 0: '>'}[raw[1] + 256 * raw[0]]
            count = struct.Struct(order + 'I')
            sec, nanosec = struct.unpack_from(order + 'iI', raw, 4)
            strings: list[str] = []
            frame, at = self._string(raw, count, 12)
            at += -(at - 4) % 4
            (names_count,), at = count.unpack_from(raw, at), at + 4
            for _ in range(names_count):
                at += -(at - 4) % 4
                name, at = self._string(raw, count, at)
                strings.append(name)
            for _ in range(2):  # position, velocity: skipped
                _, at = self._doubles(raw, order, count, at, read=False)
            efforts, at = self._doubles(raw, order, count, at, read=True)
        except (KeyError, IndexError, struct.error, UnicodeDecodeError, ValueError):
            raise WireError(f'{self.type_name}: {len(raw)} bytes (encapsulation '
                            f'{bytes(raw[:4]).hex()}) do not have the CDR layout of the type'
                            ) from None
        return sec * NS_PER_S + nanosec, frame, tuple(strings), efforts

    @staticmethod
    def _string(raw: bytes, count: struct.Struct, at: int) -> tuple[str, int]:
        (length,) = count.unpack_from(raw, at)
        end = at + 4 + length
        if length < 1 or end > len(raw) or raw[end - 1]:
            raise ValueError('not a CDR string')
        return bytes(raw[at + 4:end - 1]).decode('utf-8'), end

    @staticmethod
    def _doubles(raw: bytes, order: str, count: struct.Struct, at: int, *, read: bool
                 ) -> tuple[tuple[float, ...], int]:
        at += -(at - 4) % 4
        (n,), at = count.unpack_from(raw, at), at + 4
        if n:
            at += -(at - 4) % 8
        if at + 8 * n > len(raw):
            raise ValueError('sequence past the end')
        values = struct.unpack_from(f'{order}{n}d', raw, at) if read else ()
        return values, at + 8 * n


class _Vector3Encoder:
    """Encoder of a Header-led type holding one vector.

    ``encode(stamp_ns, x, y, z) -> bytes`` of a Header-led type whose doubles are ``before``, the
    vector x, y, z, ``after`` (fixed bytes), ready for ``publisher.publish``.
    """

    what, unit = 'vector', ''

    def __init__(self, frame_id: str, *, before: bytes = b'', after: bytes = b'') -> None:
        self.frame_id = frame_id
        self._block = _frame_block(frame_id) + before
        self._after = after
        self._pack = struct.Struct(f'<4siI{len(self._block)}s3d{len(after)}s').pack

    def encode(self, stamp_ns: int, x: float, y: float, z: float) -> bytes:
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        try:
            return self._pack(CDR_LE, sec, nanosec, self._block, x, y, z, self._after)
        except struct.error:
            _split(stamp_ns)
            raise WireError(f'{self.what} ({x!r}, {y!r}, {z!r}){self.unit} is not 3 floats'
                           ) from None


class WrenchEncoder(_Vector3Encoder):
    """Encoder of a WrenchStamped: ``encode(stamp_ns, τx, τy, τz) -> bytes``.

    A WrenchStamped in ``frame_id`` with torque τ (N·m) and zero force, ready for
    ``publisher.publish``.
    """

    what, unit = 'torque', ' N·m'

    def __init__(self, frame_id: str) -> None:
        super().__init__(frame_id, before=bytes(24))  # the zero force precedes the torque


class Vector3StampedEncoder(_Vector3Encoder):
    """Encoder of a Vector3Stamped: ``encode(stamp_ns, x, y, z) -> bytes``.

    A Vector3Stamped in ``frame_id`` (the controller's ``magnetorquer/dipole``, A·m², body frame).
    """

    what, unit = 'dipole', ' A·m²'


class MagneticFieldEncoder(_Vector3Encoder):
    """Encoder of a MagneticField: ``encode(stamp_ns, Bx, By, Bz) -> bytes``.

    A MagneticField in ``frame_id`` (T) with the ``covariance`` fixed here (9 values, row-major, T²;
    zero by default).
    """

    what, unit = 'magnetic field', ' T'

    def __init__(self, frame_id: str, *, covariance: Sequence[float] | None = None) -> None:
        super().__init__(frame_id, after=struct.pack(
            '<9d', *_doubles(covariance, 9, 'magnetic_field_covariance')))


class JointCommandsEncoder:
    """Encoder of the allocator's two outputs, Float64MultiArray and JointState.

    ``encode(stamp_ns, commands) -> (Float64MultiArray bytes, JointState bytes)``.

    The allocator's ``commands`` (one value per joint, no layout dimensions) and ``joint_commands``
    (header stamp and ``frame_id``, ``name`` = ``joints``, no position or velocity, ``effort`` = the
    commands), for ``len(joints)`` commands.

    JointState after the stamp: frame_id, the names (a uint32 count, then each a 4-aligned
    string), two empty sequences, the effort count and, aligned to 8, the doubles; fixed for
    given frame_id and joints, so compiled once. Float64MultiArray: dim count 0,
    data_offset 0, the data count, 4 bytes of padding, the doubles.
    """

    def __init__(self, frame_id: str, joints: Sequence[str]) -> None:
        count = len(joints)
        head = bytearray(_string(frame_id, 'frame_id'))
        for field in (struct.pack('<I', count), *(_string(n, 'joint name') for n in joints)):
            head += bytes(-(8 + len(head)) % 4) + field  # body offset 8: after the stamp
        head += bytes(-(8 + len(head)) % 4) + struct.pack('<III', 0, 0, count)
        head += bytes(-(8 + len(head)) % 8)
        self.count = count
        self._state = struct.Struct(f'<4siI{len(head)}s{count}d').pack
        self._head = bytes(head)
        self._array = struct.Struct(f'<4sIII4x{count}d').pack

    def encode(self, stamp_ns: int, commands: Sequence[float]) -> tuple[bytes, bytes]:
        """Encode ``commands`` stamped ``stamp_ns`` as both messages' bytes."""
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        try:
            return (self._array(CDR_LE, 0, 0, self.count, *commands),
                    self._state(CDR_LE, sec, nanosec, self._head, *commands))
        except struct.error:
            _split(stamp_ns)
            raise WireError(f'commands {list(commands)} are not {self.count} floats') from None


class ImuEncoder:
    """Encoder of an Imu.

    ``encode(stamp_ns, orientation, angular_velocity, linear_acceleration=(0, 0, 0)) -> bytes``.

    An Imu in ``frame_id`` with the attitude quaternion (x, y, z, w) of that frame in the world
    frame, ω in rad/s and a in m/s², and the covariances fixed here (9 values each, row-major; zero
    by default; REP-145: element 0 = −1 marks a quantity not reported).
    """

    def __init__(self, frame_id: str, *, orientation_covariance: Sequence[float] | None = None,
                 angular_velocity_covariance: Sequence[float] | None = None,
                 linear_acceleration_covariance: Sequence[float] | None = None) -> None:
        self.frame_id = frame_id
        self._block = _frame_block(frame_id)
        covariances = [struct.pack('<9d', *_doubles(values, 9, name)) for name, values in (
            ('orientation_covariance', orientation_covariance),
            ('angular_velocity_covariance', angular_velocity_covariance),
            ('linear_acceleration_covariance', linear_acceleration_covariance))]
        self._orientation_cov, self._angular_cov, self._linear_cov = covariances
        self._pack = struct.Struct(f'<4siI{len(self._block)}s4d72s3d72s3d72s').pack

    def encode(self, stamp_ns: int, orientation: Sequence[float],
               angular_velocity: Sequence[float],
               linear_acceleration: Sequence[float] = _ZERO3) -> bytes:
        """Encode one Imu stamped ``stamp_ns``."""
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        try:
            return self._pack(CDR_LE, sec, nanosec, self._block, *orientation,
                              self._orientation_cov, *angular_velocity, self._angular_cov,
                              *linear_acceleration, self._linear_cov)
        except struct.error:
            _split(stamp_ns)
            raise WireError(f'orientation {orientation!r} (4 floats), angular velocity '
                            f'{angular_velocity!r} and linear acceleration '
                            f'{linear_acceleration!r} (3 floats each) do not fit an Imu'
                            ) from None


def encode_clock(stamp_ns: int) -> bytes:
    """A rosgraph_msgs/Clock at ``stamp_ns`` (the sim time, ns), ready for ``publish``."""
    sec, nanosec = _split(stamp_ns)
    return _CLOCK.pack(CDR_LE, sec, nanosec)

