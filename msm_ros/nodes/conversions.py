# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Conversions of ROS messages or their bytes to vectors (SI, REP-103) and stamps (ns).

The per-sample path of the nodes is on bytes (:mod:`msm_ros.nodes.wire`); the message-object
helpers serve tests and tools.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterable
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Vector3
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from visualization_msgs.msg import Marker, MarkerArray

from msm_ros.nodes.wire import ImuEncoder, MagneticFieldEncoder
from msm_ros.physics.rigid_body import InertiaTensor, PrincipalAxis
from msm_ros.units import NS_PER_S
from msm_ros.view.scene import ARROWS, BODY_SIZE, INERTIAL_FRAME, Frame, Scene, Throttle

__all__ = ['to_vector3', 'stamp_from_ns', 'set_stamp', 'stamp_to_ns', 'imu_encoder',
           'magnetic_field_encoder', 'NO_LINEAR_ACCELERATION', 'qos_profile', 'diagnostic_array',
           'SceneMessages', 'ScenePublisher']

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


def _marker(kind: int, marker_id: int, rgba: tuple[float, float, float, float],
            scale: Iterable[float]) -> Marker:
    marker = Marker(ns='msm', id=marker_id, type=kind, action=Marker.ADD)
    marker.header.frame_id = INERTIAL_FRAME
    marker.scale.x, marker.scale.y, marker.scale.z = (float(v) for v in scale)
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = rgba
    marker.pose.orientation.w = 1.0
    return marker


class _Template:
    """A message serialized once; per use only its marked fields are rewritten in the bytes.

    Each variable field is set to a sentinel (a double or int32 found exactly once in the
    bytes) before serializing, so its offset is known; CDR's layout does not depend on values.
    """

    def __init__(self, message: Any, fields: Iterable[tuple[str, Any, Any]]) -> None:
        self._fields = list(fields)  # (code, parent, attribute)
        for k, (code, parent, name) in enumerate(self._fields):
            setattr(parent, name, _SENTINEL[code] + k)
        self.bytes = bytearray(serialize_message(message))
        self._offsets = []
        for code, parent, name in self._fields:
            pattern = struct.pack('<' + code, getattr(parent, name))
            at = self.bytes.find(pattern)
            if at < 0 or self.bytes.find(pattern, at + 1) >= 0:
                raise RuntimeError(f'sentinel of {name} not found once')  # a layout surprise
            self._offsets.append(at)
        self._pack = struct.Struct('<' + ''.join(code for code, _, _ in self._fields)).pack

    def fill(self, values: Iterable[float | int]) -> bytes:
        """The bytes with the marked fields set to ``values``, in the order they were given."""
        packed = self._pack(*values)
        out, at = self.bytes, 0
        for (code, _, _), offset in zip(self._fields, self._offsets, strict=True):
            size = 8 if code == 'd' else 4
            out[offset:offset + size] = packed[at:at + size]
            at += size
        return bytes(out)


#: Sentinel bases: float64 values and int32s that occur in no real message.
_SENTINEL = {'d': 1.0e-300, 'i': 0x5EC00000, 'I': 0x3AC00000}


def _stamp_fields(header: Any) -> list[tuple[str, Any, str]]:
    return [('i', header.stamp, 'sec'), ('I', header.stamp, 'nanosec')]


def _xyz(parent: Any, names: str = 'xyz') -> list[tuple[str, Any, str]]:
    return [('d', parent, name) for name in names]


class SceneMessages:
    """``pose`` and ``markers`` of a :class:`~msm_ros.view.scene.Scene` as bytes, patched per scene.

    Markers (ns ``msm``, frame :data:`~msm_ros.view.scene.INERTIAL_FRAME`): 0 the body (CUBE or
    SPHERE), 1–3 the arrows of L, ω, τ, 4 the target axis (LINE_LIST), 5 the label. Serialized
    once (rclpy); each scene rewrites stamps, orientations and points in place (≈ 10 µs against
    ≈ 100 µs for serializing the messages again; docs/visualization.md).
    """

    def __init__(self, scene: Scene) -> None:
        shape = scene.shape
        self.scene = scene
        pose = PoseStamped()
        pose.header.frame_id = INERTIAL_FRAME
        self._pose = _Template(pose, _stamp_fields(pose.header)
                               + _xyz(pose.pose.orientation, 'xyzw'))
        kind = Marker.CUBE if shape.kind == 'box' else Marker.SPHERE
        body = _marker(kind, 0, (0.7, 0.7, 0.75, 0.6), shape.size)
        arrows = [_marker(Marker.ARROW, 1 + k, rgba, (0.04, 0.08, 0.12))
                  for k, (_, rgba) in enumerate(ARROWS)]
        axis = _marker(Marker.LINE_LIST, 4, (0.9, 0.8, 0.1, 1.0), (0.02, 0.0, 0.0))
        label = _marker(Marker.TEXT_VIEW_FACING, 5, (1.0, 1.0, 1.0, 1.0), (0.0, 0.0, 0.06))
        label.pose.position.z = 1.4 * BODY_SIZE
        label.text = scene.label
        for marker in (*arrows, axis):
            marker.points = [Point(), Point()]
        markers = [body, *arrows, *([axis] if scene.target is not None else []), label]
        fields = [field for marker in markers for field in _stamp_fields(marker.header)]
        fields += _xyz(body.pose.orientation, 'xyzw')
        for arrow in arrows:
            fields += _xyz(arrow.points[1])
        if scene.target is not None:
            fields += _xyz(axis.points[0]) + _xyz(axis.points[1])
        self._stamps = len(markers)
        self._markers = _Template(MarkerArray(markers=markers), fields)

    def update(self, stamp_ns: int, frame: Frame) -> tuple[bytes, bytes]:
        """The PoseStamped and MarkerArray bytes of ``frame`` stamped ``stamp_ns`` (sim time)."""
        stamp = divmod(stamp_ns, NS_PER_S)
        values = [*stamp * self._stamps, *frame.shape_quaternion.tolist(),
                  *frame.arrows.ravel().tolist()]
        if frame.axis is not None:
            values += [*(-frame.axis).tolist(), *frame.axis.tolist()]
        return (self._pose.fill([*stamp, *frame.quaternion.tolist()]),
                self._markers.fill(values))


class ScenePublisher:
    """``pose`` and ``markers`` of a node with ``visualization`` (:func:`visualization_specs`).

    The scene's arrow scales come from the first state shown (:class:`Scene`).
    """

    def __init__(self, node: Any, parameters: Any, inertia: InertiaTensor,
                 target: PrincipalAxis | None) -> None:
        self._inertia, self._target = inertia, target
        self._throttle = Throttle(parameters['visualization_period'],
                                  parameters['visualization_max_rate'])
        self._messages: SceneMessages | None = None
        self.publishers = (node.create_publisher(PoseStamped, 'pose', 10),
                           node.create_publisher(MarkerArray, 'markers', 10))

    def due(self, stamp_ns: int) -> bool:
        """True if the state stamped ``stamp_ns`` is to be shown (:class:`Throttle`)."""
        return self._throttle.due(stamp_ns, time.monotonic())

    def publish(self, stamp_ns: int, quaternion: Any, momentum: Any, torque: Any) -> None:
        """The scene of attitude ``quaternion`` (x, y, z, w), body-frame L and τ, now."""
        if self._messages is None:
            self._messages = SceneMessages(Scene(self._inertia, momentum, self._target))
        frame = self._messages.scene.frame(quaternion, momentum, torque)
        for publisher, data in zip(self.publishers, self._messages.update(stamp_ns, frame),
                                   strict=True):
            publisher.publish(data)
