# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""IGRF-14 in Earth-fixed axes against the IAGA's igrf14syn, and against WMM2025 along an orbit.

Reference values: geocentric points computed with the IAGA's Fortran synthesis program
igrf14syn (JuliaSpace/IGRF_Test, used by SatelliteToolboxGeomagneticField.jl); WMM2025 is
``ahrs``' (checked first on the WMM2025 test values it ships).
"""

from __future__ import annotations

from datetime import date, datetime, timezone
from importlib.resources import files

import numpy as np
import pytest
from ahrs.common.frames import ecef2geodetic
from ahrs.utils.wmm import WMM
from ppigrf.ppigrf import yearfrac_to_datetime

from msm_ros.environment.igrf import check_date, igrf_ecef
from msm_ros.environment.orbit import ISS_LIKE_TLE as ISS
from msm_ros.environment.orbit import TleOrbit
from msm_ros.environment.orbit_table import rotate_z
from msm_ros.errors import ConfigError

#: igrf14syn, geocentric: decimal year, radius km, colatitude °, east longitude °, X (north),
#: Y (east), Z (down), nT.
IGRF14SYN = [
    (1900.0, 6610.46, 68.00, 165.11, 27405.59329, 3074.66838, 17132.54518),
    (1949.3, 6738.43, 89.92, 55.30, 28321.59739, -1639.20107, -9689.29713),
    (1991.7, 7895.51, 34.52, 186.99, 9961.03296, 1855.53539, 25360.82131),
    (2012.2, 6455.32, 4.81, 190.69, 716.25521, 404.85533, 54898.32179),
    (2019.6, 7239.98, 41.70, 23.47, 14510.71642, 1050.50604, 30315.14930),
    (2022.1, 7207.24, 46.47, 114.85, 17343.43338, -1717.75319, 33139.75721),
    (2027.9, 6518.00, 45.06, 138.29, 23401.96250, -4296.86589, 42525.97951),
]


def _spherical_basis(colatitude: float, longitude: float) -> np.ndarray:
    """Rows r̂, θ̂ (south), φ̂ (east) in ECEF axes."""
    st, ct, sp, cp = np.sin(colatitude), np.cos(colatitude), np.sin(longitude), np.cos(longitude)
    return np.array([[st * cp, st * sp, ct], [ct * cp, ct * sp, -st], [-sp, cp, 0.0]])


@pytest.mark.parametrize('year, radius, colatitude, longitude, x, y, z', IGRF14SYN)
def test_igrf_matches_igrf14syn_values(year, radius, colatitude, longitude, x, y, z):
    moment = yearfrac_to_datetime(np.array([year]))[0].replace(tzinfo=timezone.utc)
    basis = _spherical_basis(np.radians(colatitude), np.radians(longitude))
    field = igrf_ecef(radius * 1e3 * basis[0], moment) * 1e9
    b_r, b_theta, b_phi = basis @ field
    np.testing.assert_allclose([-b_theta, b_phi, -b_r], [x, y, z], atol=0.1)  # nT


def test_igrf_batch_equals_points_one_by_one():
    moment = datetime(2025, 6, 1, tzinfo=timezone.utc)
    points = np.array([[7e6, 1e6, 2e6], [-3e6, 5e6, -4e6]])
    together = igrf_ecef(points, moment)
    for point, field in zip(points, together, strict=True):
        np.testing.assert_allclose(igrf_ecef(point, moment), field, rtol=1e-12)


@pytest.mark.parametrize('moment', [datetime(1899, 12, 31, tzinfo=timezone.utc),
                                    datetime(2030, 1, 2, tzinfo=timezone.utc)])
def test_date_outside_igrf14_is_refused(moment):
    with pytest.raises(ConfigError, match='outside the IGRF-14 validity 1900-01-01 to 2030'):
        check_date(moment)


def _wmm_test_values() -> list[list[float]]:
    text = (files('ahrs') / 'utils' / 'WMM2025' / 'WMM2025_TEST_VALUES.txt').read_text()
    return [[float(v) for v in line.split()[:7]] for line in text.splitlines()
            if line.strip() and not line.startswith('#')]


def test_ahrs_wmm2025_matches_its_published_test_values():
    wmm = WMM()
    for year, height, latitude, longitude, x, y, z in _wmm_test_values():
        wmm.magnetic_field(latitude, longitude, height, date=year)
        np.testing.assert_allclose([wmm.X, wmm.Y, wmm.Z], [x, y, z], atol=0.15)  # 0.1 nT rounding


def _wmm_ecef(wmm: WMM, position: np.ndarray, day: date) -> np.ndarray:
    """WMM2025's B (T) in ECEF axes at an ECEF position (m)."""
    latitude, longitude, height = ecef2geodetic(*position)
    wmm.magnetic_field(latitude, longitude, height / 1e3, date=day)
    la, lo = np.radians(latitude), np.radians(longitude)
    north = np.array([-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)])
    east = np.array([-np.sin(lo), np.cos(lo), 0.0])
    down = -np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
    return (wmm.X * north + wmm.Y * east + wmm.Z * down) * 1e-9


def test_igrf_agrees_with_wmm2025_along_an_iss_orbit():
    orbit = TleOrbit(ISS)
    times = np.linspace(0.0, orbit.period(), 25)[:-1]
    earth_fixed = rotate_z(-orbit.sidereal_angle(times), orbit.states(times)[0])
    igrf = igrf_ecef(earth_fixed, orbit.start)
    wmm = WMM()
    wmm_field = np.array([_wmm_ecef(wmm, p, orbit.start.date()) for p in earth_fixed])
    # two main-field models of 2025 from the same data (WMM to degree 12, IGRF to 13): they
    # differ by ≲ 10 nT at 420 km (8.3 nT measured), < 0.05 % of |B| ≥ 22 µT here
    assert np.max(np.linalg.norm(wmm_field - igrf, axis=1)) < 20e-9
    assert np.min(np.linalg.norm(igrf, axis=1)) > 2e-5
