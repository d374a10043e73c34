# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The 3-D scene of the body (pure): its shape, pose and the arrows of L, ω and τ.

:class:`Scene` turns a state (attitude quaternion body → inertial, body-frame L (N·m·s) and τ
(N·m), σ) into plain arrays in the inertial frame :data:`INERTIAL_FRAME` (m for lengths): the
nodes make ``pose`` and ``markers`` of them, msm_analyze its animation. The body is the uniform
box of σ's principal moments, or, for a σ no solid has (the paper's (10, 5, 1)), its inertia
ellipsoid; the arrows follow eq. MPdotL's L, ω = σ⁻¹L and the torque of eq. tau.servo.L.
Scales and the honest shape: docs/visualization.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from msm_ros.physics.attitude import compose
from msm_ros.physics.rigid_body import InertiaTensor, PrincipalAxis
from msm_ros.typing import Array
from msm_ros.units import NS_PER_S

__all__ = ['INERTIAL_FRAME', 'BODY_SIZE', 'TORQUE_HORIZON', 'BodyShape', 'body_shape',
           'Frame', 'Scene', 'ARROWS', 'Throttle']

#: The inertial frame of pose, markers and /tf (REP-105 style name; the orbit's ECI/TEME).
INERTIAL_FRAME = 'world'
#: m: the body's largest dimension; each arrow's length at its reference magnitude.
BODY_SIZE = 1.0
#: s: τ is drawn as the change of L it makes in this time (at the scale of the L arrow).
TORQUE_HORIZON = 100.0
#: The arrows, in marker order: name, RGBA colour.
ARROWS = (('L', (0.15, 0.4, 1.0, 1.0)), ('omega', (0.1, 0.75, 0.2, 1.0)),
          ('tau', (1.0, 0.25, 0.15, 1.0)))


@dataclass(frozen=True)
class BodyShape:
    """What is drawn for the body: a box or an ellipsoid in σ's principal axes.

    ``size`` is the full extent (edges or diameters, m) along the principal axes (ascending
    moments); ``axes`` the proper rotation principal axes → body frame; ``note`` says what it is.
    """

    kind: str
    size: Array
    axes: Rotation
    note: str


def body_shape(inertia: InertiaTensor, size: float = BODY_SIZE) -> BodyShape:
    """The uniform box of σ's principal moments, else its inertia ellipsoid.

    A uniform box of mass m has I_i = m(a_j² + a_k²)/12, so a_i² ∝ I_j + I_k − I_i: real only if
    the moments obey the triangle inequality. Else the ellipsoid of semi-axes ∝ 1/√I_i (Poinsot's,
    which rolls on the invariable plane), flagged in ``note``. Scaled so the largest extent is
    ``size``.
    """
    moments = np.asarray(inertia.principal_moments, dtype=float)
    axes = np.array(inertia.principal_axes, dtype=float)
    if np.linalg.det(axes) < 0:  # eigh leaves the handedness free
        axes[:, 0] = -axes[:, 0]
    rotation = Rotation.from_matrix(axes)
    squared = moments.sum() - 2.0 * moments  # I_j + I_k − I_i
    if inertia.physical_problem is None:
        extent = np.sqrt(np.maximum(squared, 0.0))
        extent = np.maximum(extent / extent.max(), 0.01) * size  # a flat plate stays visible
        return BodyShape('box', extent, rotation, 'uniform box of σ')
    extent = size * np.sqrt(moments[0] / moments)
    return BodyShape('ellipsoid', extent, rotation,
                     'σ breaks the triangle inequality: no solid has it; drawn: its inertia '
                     'ellipsoid (semi-axes ∝ 1/√I)')


@dataclass(frozen=True)
class Frame:
    """One state of the scene, in the inertial frame.

    ``quaternion`` (x, y, z, w) is the attitude body → inertial; ``shape_quaternion`` the
    orientation of the :class:`BodyShape`; ``arrows`` (3, 3) the ends of the L, ω, τ arrows
    from the origin (m, :data:`ARROWS` order); ``axis`` the end of the target axis line drawn
    from −axis to +axis (None: no target).
    """

    quaternion: Array
    shape_quaternion: Array
    arrows: Array
    axis: Array | None


class Scene:
    """The geometry of one body's view; :meth:`frame` per state.

    Args:
        inertia: σ in the body frame.
        momentum: a reference L (N·m·s, body frame; e.g. L(0)): its |L| and |σ⁻¹L| are drawn
            :data:`BODY_SIZE` long.
        target: the principal axis the servo aligns L with, drawn as a line; None for none.
    """

    def __init__(self, inertia: InertiaTensor, momentum: Array,
                 target: PrincipalAxis | None = None) -> None:
        self.inertia = inertia
        self.shape = body_shape(inertia)
        reference = np.asarray(momentum, dtype=float)
        norm = float(np.linalg.norm(reference)) or 1.0
        rate = float(np.linalg.norm(inertia.angular_velocity(reference))) or 1.0
        #: m per unit of L, ω and τ, per arrow
        self.scales = np.array([BODY_SIZE / norm, BODY_SIZE / rate,
                                BODY_SIZE * TORQUE_HORIZON / norm])
        self.target = target
        self._axis = None if target is None else 1.3 * BODY_SIZE * np.asarray(
            inertia.principal_axes, dtype=float)[:, target.index]
        x, y, z, w = self.shape.axes.as_quat().tolist()
        self._shape_quaternion = (x, y, z, w)
        self._vectors = np.zeros((3 if self._axis is None else 4, 3))  # body frame, m
        if self._axis is not None:
            self._vectors[3] = self._axis
        #: what the scene shows, for its text marker and the animation's title
        self.label = (f'{self.shape.kind}: {self.shape.note}; arrows: L, ω, τ (×'
                      f'{TORQUE_HORIZON:g} s)' + ('' if target is None
                                                   else f'; line: target {target.label}'))

    def frame(self, quaternion: Array, momentum: Array, torque: Array) -> Frame:
        """The scene at attitude ``quaternion`` (x, y, z, w), body-frame L and τ."""
        attitude = Rotation.from_quat(quaternion)  # normalized
        unit = attitude.as_quat()
        momentum = np.asarray(momentum, dtype=float)
        self._vectors[0] = momentum * self.scales[0]
        self._vectors[1] = self.inertia.angular_velocity(momentum) * self.scales[1]
        self._vectors[2] = np.asarray(torque, dtype=float) * self.scales[2]
        inertial = self._vectors @ attitude.as_matrix().T
        x, y, z, w = unit.tolist()
        return Frame(quaternion=unit, shape_quaternion=np.array(compose((x, y, z, w),
                                                                        self._shape_quaternion)),
                     arrows=inertial[:3], axis=None if self._axis is None else inertial[3])


class Throttle:
    """Scenes for the eye: one per ``period`` s of stamp time, at most ``max_rate`` per wall s.

    The wall cap (0: none) keeps a lockstep run, many times faster than real time, from paying
    for scenes no one can see (docs/visualization.md, the wall cap).
    """

    def __init__(self, period: float, max_rate: float) -> None:
        self.period_ns = int(round(period * NS_PER_S))
        self.wall_period = 1.0 / max_rate if max_rate else 0.0
        self._next_ns: int | None = None
        self._next_wall = -np.inf

    def due(self, stamp_ns: int, now: float) -> bool:
        """True if a scene is to go out for ``stamp_ns`` (ns) at ``now`` (s, steady clock)."""
        if (self._next_ns is not None and stamp_ns < self._next_ns) or now < self._next_wall:
            return False
        self._next_ns, self._next_wall = stamp_ns + self.period_ns, now + self.wall_period
        return True
