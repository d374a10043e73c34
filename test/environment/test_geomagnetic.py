# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The tilted-dipole field along a circular orbit (pure): geometry, the dipole formula, frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.environment.geomagnetic import (
    EARTH_MU,
    EARTH_RADIUS,
    EARTH_ROTATION_RATE,
    DipoleOrbitField,
    rotate_inverse,
)
from msm_ros.errors import ConfigError

LEO = DipoleOrbitField()


def test_defaults_are_a_500_km_51_6_degree_94_minute_orbit():
    assert LEO.altitude == 500e3 and math.isclose(LEO.inclination, math.radians(51.6))
    assert LEO.field_strength == 3.12e-5
    radius = EARTH_RADIUS + 500e3
    assert math.isclose(LEO.period, 2 * math.pi * math.sqrt(radius ** 3 / EARTH_MU))
    assert 5600.0 < LEO.period < 5700.0


def test_the_orbit_is_a_circle_in_the_inclined_plane():
    times = np.linspace(0.0, LEO.period, 50)
    positions = LEO.position(times)
    np.testing.assert_allclose(np.linalg.norm(positions, axis=1), LEO.radius, rtol=1e-14)
    i = LEO.inclination
    normal = np.array([0.0, -math.sin(i), math.cos(i)])  # raan 0: node on +x
    np.testing.assert_allclose(positions @ normal, 0.0, atol=1e-8 * LEO.radius)
    np.testing.assert_allclose(LEO.position(LEO.period), LEO.position(0.0), atol=1e-6)
    assert np.max(positions[:, 2]) == pytest.approx(LEO.radius * math.sin(i), rel=1e-3)


def test_untilted_dipole_is_north_at_equator_down_at_pole():
    field = DipoleOrbitField(dipole_tilt=0.0, inclination=math.pi / 2)
    scale = 3.12e-5 * (EARTH_RADIUS / field.radius) ** 3
    np.testing.assert_allclose(field.inertial(0.0), [0.0, 0.0, scale], rtol=1e-12, atol=1e-20)
    over_pole = field.inertial(field.period / 4)  # u = 90°: over the north pole
    np.testing.assert_allclose(over_pole, [0.0, 0.0, -2.0 * scale], rtol=1e-12, atol=1e-19)


def test_equatorial_orbit_of_untilted_dipole_sees_constant_b():
    field = DipoleOrbitField(dipole_tilt=0.0, inclination=0.0)
    samples = field.inertial(np.linspace(0.0, 3 * field.period, 40))
    np.testing.assert_allclose(samples, np.broadcast_to(samples[0], samples.shape), atol=1e-20)


def test_the_field_is_minus_the_gradient_of_the_dipole_potential():
    rng = np.random.default_rng(3)
    time = 1234.0
    axis = LEO.dipole_axis(time)
    k = LEO.field_strength * EARTH_RADIUS ** 3

    def potential(r):
        return k * (axis @ r) / np.linalg.norm(r) ** 3

    for position in rng.normal(size=(5, 3)) * 7e6:
        step = 1.0  # m
        gradient = np.array([(potential(position + step * e) - potential(position - step * e))
                             / (2 * step) for e in np.eye(3)])
        np.testing.assert_allclose(LEO.at(position, time), -gradient, rtol=1e-7)


def test_dipole_axis_is_tilted_and_turns_once_a_sidereal_day():
    axis = LEO.dipole_axis(0.0)
    assert math.isclose(math.acos(-axis[2]), math.radians(9.4), rel_tol=1e-12)
    day = 2 * math.pi / EARTH_ROTATION_RATE
    np.testing.assert_allclose(LEO.dipole_axis(day), axis, atol=1e-12)
    np.testing.assert_allclose(LEO.dipole_axis(day / 2)[:2], -axis[:2], atol=1e-12)


def test_field_along_default_orbit_is_one_to_two_equatorial():
    strength = np.linalg.norm(LEO.inertial(np.linspace(0.0, 86400.0, 5000)), axis=1)
    equatorial = 3.12e-5 * (EARTH_RADIUS / LEO.radius) ** 3
    assert equatorial * (1 - 1e-9) <= strength.min() < 1.01 * equatorial
    assert 1.7 * equatorial < strength.max() < 2.0 * equatorial


def test_body_field_is_the_inertial_field_in_plant_attitude():
    rotation = Rotation.from_rotvec([0.3, -1.2, 0.7])
    quaternion = tuple(rotation.as_quat().tolist())
    inertial = LEO.inertial(500.0)
    body = LEO.body(500.0, quaternion)
    np.testing.assert_allclose(rotation.apply(body), inertial, rtol=0.0, atol=1e-20)
    np.testing.assert_allclose(LEO.body(500.0, rotation), body, rtol=0.0, atol=1e-20)
    np.testing.assert_allclose(rotate_inverse(quaternion, [1.0, 2.0, 3.0]),
                               rotation.inv().apply([1.0, 2.0, 3.0]), atol=1e-15)


@pytest.mark.parametrize('name, value, match', [
    ('inclination', 51.6, r'\[0, π\] rad, got 51.6 \(radians, not degrees\?\)'),
    ('altitude', -1.0, 'altitude must be > 0'),
    ('field_strength', 0.0, 'field_strength must be > 0'),
    ('raan', math.nan, 'raan must be finite'),
])
def test_bad_orbit_parameters_are_refused_naming_the_value(name, value, match):
    with pytest.raises(ConfigError, match=match):
        DipoleOrbitField(**{name: value})
