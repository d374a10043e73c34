# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The SGP4 orbit and its frames against published values: Vallado's verification vectors
(shipped with the sgp4 package), the GMST of Vallado's example 3-5 and the TEME → ITRF example
of Vallado et al. (AIAA 2006-6753); bad TLEs and epochs refused with the line and the reason."""

from __future__ import annotations

from datetime import datetime, timedelta, timezone
from importlib.resources import files

import numpy as np
import pytest
from sgp4 import io as tle_io

from msm_ros.environment.orbit import ISS_LIKE_TLE, TleOrbit, parse_epoch, sidereal_angle
from msm_ros.environment.orbit_table import rotate_z
from msm_ros.errors import ConfigError

ISS = ISS_LIKE_TLE


def _verification(satellite: str) -> tuple[tuple[str, str], np.ndarray]:
    """The TLE of ``satellite`` in SGP4-VER.TLE and its rows of tcppver.out (min, r km, v km/s)."""
    lines = (files('sgp4') / 'SGP4-VER.TLE').read_text().splitlines()
    tle = tuple(next(line[:69] for line in lines if line.startswith(f'{n} {satellite}'))
                for n in (1, 2))
    out = (files('sgp4') / 'tcppver.out').read_text().splitlines()
    start = out.index(f'{int(satellite)} xx') + 1
    rows = []
    for line in out[start:]:
        if 'xx' in line:
            break
        rows.append([float(x) for x in line.split()[:7]])
    return (tle[0], tle[1]), np.array(rows)


def test_sgp4_matches_vallado_verification_vectors_of_00005():
    tle, rows = _verification('00005')
    position, velocity, error = TleOrbit(tle).states(rows[:, 0] * 60.0)
    assert not error.any()
    np.testing.assert_allclose(position / 1e3, rows[:, 1:4], atol=1e-6)  # km
    np.testing.assert_allclose(velocity / 1e3, rows[:, 4:7], atol=1e-9)  # km/s


def test_gmst_matches_vallado_example_3_5():
    # 1992-08-20 12:14 UT1: θ_GMST = 152.578787886° (Vallado, Fundamentals, ex. 3-5)
    moment = datetime(1992, 8, 20, 12, 14, tzinfo=timezone.utc)
    assert np.degrees(sidereal_angle(moment, 0.0))[0] == pytest.approx(152.578787886, abs=1e-6)


def test_teme_to_earth_fixed_matches_vallado_to_polar_motion():
    # AIAA 2006-6753: r_TEME at 2004-04-06 07:51:28.386009 UTC (UT1 − UTC = −0.4399619 s)
    ut1 = datetime(2004, 4, 6, 7, 51, 28, 386009, tzinfo=timezone.utc) + timedelta(
        seconds=-0.4399619)
    teme = np.array([[5094.18016210, 6127.64465950, 6380.34453270]])
    itrf = np.array([-1033.4793830, 7901.2952754, 6380.3565958])
    earth_fixed = rotate_z(-sidereal_angle(ut1, 0.0), teme)[0]
    # the ≲ 15 m left is the polar motion (x_p, y_p ≈ 0.14″, 0.33″) this frame neglects
    assert np.linalg.norm(earth_fixed - itrf) * 1e3 < 20.0


def test_tle_epoch_is_sim_time_zero_by_default():
    orbit = TleOrbit(ISS)
    assert orbit.start == datetime(2025, 1, 1, 12, tzinfo=timezone.utc)
    radius = np.linalg.norm(orbit.states(np.array([0.0]))[0][0])
    assert 6.7e6 < radius < 6.9e6


def test_epoch_shifts_sim_time_zero():
    later = parse_epoch('2025-01-01T13:00:00Z')
    shifted = TleOrbit(ISS, later).states(np.array([0.0]))[0]
    own = TleOrbit(ISS).states(np.array([3600.0]))[0]
    np.testing.assert_allclose(shifted, own, atol=1e-6)


@pytest.mark.parametrize('lines, reason', [
    ((ISS[0],), 'needs the two lines'),
    ((ISS[0][:60], ISS[1]), 'tle line 1: needs 69 characters'),
    ((ISS[0], ISS[1][:-1] + str((int(ISS[1][-1]) + 1) % 10)), 'checksum'),
    ((ISS[0], tle_io.fix_checksum('3' + ISS[1][1:68])), 'line 2'),
])
def test_malformed_tle_is_refused_with_line_and_reason(lines, reason):
    with pytest.raises(ConfigError, match=reason):
        TleOrbit(lines)


def test_orbit_the_propagator_rejects_is_refused():
    # Vallado's 33334: "try and check error code 2"; SGP4 answers 3 (perturbed eccentricity)
    tle, _ = _verification('33334')
    with pytest.raises(ConfigError, match=r'SGP4 refuses the orbit.*eccentricity'):
        TleOrbit(tuple(tle_io.fix_checksum(line[:68]) for line in tle))  # its sum is off


@pytest.mark.parametrize('text', ['2025-13-01T00:00:00Z', 'yesterday', '2025/01/01'])
def test_bad_epoch_format_is_refused(text):
    with pytest.raises(ConfigError, match='ISO 8601'):
        parse_epoch(text)
