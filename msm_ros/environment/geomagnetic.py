# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The geomagnetic field along a circular orbit: a tilted dipole (pure numpy/scipy).

:class:`DipoleOrbitField` gives B (tesla) in the Earth-centred inertial frame (ECI: z along
Earth's rotation axis) along a circular orbit, and in the body frame as B_body = Rᵀ B_ECI
with the plant's attitude R (body → ECI). A centred dipole B = B₀(R/|r|)³[3(m̂·r̂)r̂ − m̂],
its axis tilted from Earth's and turning with it. Angles in radians; defaults a low Earth
orbit like the ISS's. Frames, conventions and the special geometries:
docs/actuation.md#the-field-model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from msm_ros.errors import ConfigError
from msm_ros.physics.attitude import Quaternion
from msm_ros.typing import Array

__all__ = ['DipoleOrbitField', 'rotate_inverse', 'rotate_inverse_batch', 'EARTH_RADIUS', 'EARTH_MU',
           'EARTH_ROTATION_RATE']


#: IGRF reference radius, m (the sphere on which B₀ is given and altitude is measured).
EARTH_RADIUS = 6.3712e6
#: Earth's gravitational parameter μ, m³/s².
EARTH_MU = 3.986004418e14
#: Earth's sidereal rotation rate ω_E, rad/s.
EARTH_ROTATION_RATE = 7.2921159e-5


@dataclass(frozen=True)
class DipoleOrbitField:
    """Tilted-dipole field B (T) seen from a circular orbit; SI units, angles in radians.

    Attributes:
        altitude: height above the sphere of radius ``earth_radius``, m (> 0).
        inclination: orbit inclination i, rad, in [0, π].
        field_strength: B₀, equatorial field at the surface, T (> 0).
        dipole_tilt: angle θ between dipole axis and rotation axis, rad, in [0, π].
        raan: right ascension of the ascending node Ω, rad.
        argument_of_latitude: u₀ at t = 0, rad.
        dipole_longitude: ECI longitude λ₀ of the dipole axis at t = 0, rad.
        earth_rotation: ω_E, rad/s (0 freezes the dipole in ECI).
        earth_radius: R, m. mu: μ, m³/s².
    """

    altitude: float = 500e3
    inclination: float = math.radians(51.6)
    field_strength: float = 3.12e-5
    dipole_tilt: float = math.radians(9.4)
    raan: float = 0.0
    argument_of_latitude: float = 0.0
    dipole_longitude: float = 0.0
    earth_rotation: float = EARTH_ROTATION_RATE
    earth_radius: float = EARTH_RADIUS
    mu: float = EARTH_MU

    def __post_init__(self) -> None:
        for name in ('altitude', 'inclination', 'field_strength', 'dipole_tilt', 'raan',
                     'argument_of_latitude', 'dipole_longitude', 'earth_rotation',
                     'earth_radius', 'mu'):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ConfigError(f'{name} must be finite, got {value}')
        for name in ('altitude', 'field_strength', 'earth_radius', 'mu'):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f'{name} must be > 0, got {getattr(self, name)}')
        for name in ('inclination', 'dipole_tilt'):
            if not 0.0 <= getattr(self, name) <= math.pi:
                raise ConfigError(f'{name} must lie in [0, π] rad, got {getattr(self, name)} '
                                  '(radians, not degrees?)')

    @property
    def radius(self) -> float:
        """Orbit radius r = R + altitude, m."""
        return self.earth_radius + self.altitude

    @property
    def mean_motion(self) -> float:
        """N = √(μ/r³), rad/s."""
        return math.sqrt(self.mu / self.radius ** 3)

    @property
    def period(self) -> float:
        """Orbital period 2π/n, s (about 5668 s at 500 km)."""
        return 2.0 * math.pi / self.mean_motion

    def position(self, time: float | Array) -> Array:
        """ECI position, m, shape (3,) or (len(time), 3)."""
        u = self.argument_of_latitude + self.mean_motion * np.asarray(time, dtype=float)
        cu, su = np.cos(u), np.sin(u)
        ci, si = math.cos(self.inclination), math.sin(self.inclination)
        co, so = math.cos(self.raan), math.sin(self.raan)
        x = co * cu - so * ci * su
        y = so * cu + co * ci * su
        z = si * su
        return self.radius * np.stack([x, y, z], axis=-1)

    def dipole_axis(self, time: float | Array) -> Array:
        """Unit dipole moment m̂ in ECI (towards the southern hemisphere), shape like position."""
        longitude = self.dipole_longitude + self.earth_rotation * np.asarray(time, dtype=float)
        st, ct = math.sin(self.dipole_tilt), math.cos(self.dipole_tilt)
        return -np.stack([st * np.cos(longitude), st * np.sin(longitude),
                          ct * np.ones_like(longitude)], axis=-1)

    def at(self, position: Array, time: float | Array = 0.0) -> Array:
        """B (T) at any ECI position (m, shape (3,) or (..., 3)) and time: the dipole formula.

        B = −∇V with V = B₀R³ (m̂·r)/|r|³ (tested against that gradient).
        """
        position = np.asarray(position, dtype=float)
        distance = np.linalg.norm(position, axis=-1, keepdims=True)
        unit = position / distance
        axis = self.dipole_axis(time)
        along = np.sum(axis * unit, axis=-1, keepdims=True)
        scale = self.field_strength * (self.earth_radius / distance) ** 3
        field: Array = scale * (3.0 * along * unit - axis)
        return field

    def inertial(self, time: float | Array) -> Array:
        """B in ECI on the orbit at time t (s), T: B₀(R/r)³[3(m̂·r̂)r̂ − m̂]."""
        return self.at(self.position(time), time)

    def body(self, time: float, attitude: Rotation | Quaternion) -> Array:
        """B in the body frame, T, for the attitude (body → ECI, the plant's convention).

        ``attitude`` is a scipy Rotation or the plant's unit quaternion (x, y, z, w)
        (:attr:`~msm_ros.physics.plant.RigidBodyPlant.quaternion`, the cheaper path).
        """
        field = self.inertial(time)
        if isinstance(attitude, Rotation):
            return np.asarray(attitude.apply(field, inverse=True), dtype=float)
        return np.array(rotate_inverse(attitude, field.tolist()), dtype=float)


def rotate_inverse(quaternion: Quaternion, vector: Sequence[float]) -> tuple[float, float, float]:
    """Rᵀv for the rotation R of the unit quaternion (x, y, z, w): inertial → body.

    v − 2w(u × v) + 2u × (u × v) with u = (x, y, z), on Python floats (operators only:
    :func:`rotate_inverse_batch` runs it on arrays).
    """
    x, y, z, w = quaternion
    a, b, c = vector
    p, q, r = y * c - z * b, z * a - x * c, x * b - y * a  # u × v
    s, t, u = y * r - z * q, z * p - x * r, x * q - y * p  # u × (u × v)
    return a - 2.0 * (w * p - s), b - 2.0 * (w * q - t), c - 2.0 * (w * r - u)


def rotate_inverse_batch(quaternions: Array, vector: Sequence[float]) -> Array:
    """:func:`rotate_inverse` of one inertial vector into B bodies: quaternions (B, 4) → (B, 3)."""
    rotate: Any = rotate_inverse  # the same operators on the component arrays
    return np.stack(rotate(tuple(quaternions.T), tuple(vector)), axis=-1)
