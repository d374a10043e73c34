# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""An orbit from a two-line element set: Vallado's SGP4 (the ``sgp4`` package) and its frames.

Contract: :class:`TleOrbit` gives position (m) and velocity (m/s) in TEME, the quasi-inertial
frame SGP4 works in (the simulator's inertial frame with ``orbit: tle``), at sim time t (s)
from ``epoch`` (UTC), and the Greenwich mean sidereal angle θ (rad) that turns TEME into the
Earth-fixed frame: r_ECEF = R_z(θ)ᵀ r_TEME (polar motion neglected, ≲ 15 m). Bad lines,
epochs and orbits the propagator rejects raise :class:`~msm_ros.errors.ConfigError` with the
line and the reason. Validation and frames: docs/physics.md#9-the-space-environment.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone

import numpy as np
from sgp4 import io as tle_io
from sgp4.api import SGP4_ERRORS, WGS72, Satrec, jday
from sgp4.earth_gravity import wgs72
from sgp4.propagation import gstime

from msm_ros.errors import ConfigError
from msm_ros.typing import Array

__all__ = ['TleOrbit', 'parse_epoch', 'sidereal_angle', 'julian_date', 'SECONDS_PER_DAY',
           'ISS_LIKE_TLE']

SECONDS_PER_DAY = 86400.0
#: An ISS-like element set: epoch 2025-01-01T12:00Z, 51.64°, ~420 km, e ≈ 0.0006.
ISS_LIKE_TLE = ('1 25544U 98067A   25001.50000000  .00016717  00000-0  10270-3 0  9000',
                '2 25544  51.6400 208.9163 0006317  69.9862  25.2906 15.49815350123454')


def parse_epoch(text: str) -> datetime:
    """A UTC instant from ISO 8601 (``2025-03-20T12:00:00Z``; no zone = UTC); ConfigError."""
    try:
        moment = datetime.fromisoformat(text.strip().replace('Z', '+00:00'))
    except ValueError as err:
        raise ConfigError(f'epoch: {text!r} is no ISO 8601 date ({err}); e.g. '
                          '2025-03-20T12:00:00Z') from err
    if moment.tzinfo is None:
        return moment.replace(tzinfo=timezone.utc)
    return moment.astimezone(timezone.utc)


def julian_date(moment: datetime) -> tuple[float, float]:
    """(whole, fraction) Julian date of a UTC instant, as ``sgp4.api.jday`` splits it."""
    utc = moment.astimezone(timezone.utc)
    seconds = utc.second + utc.microsecond * 1e-6
    whole, fraction = jday(utc.year, utc.month, utc.day, utc.hour, utc.minute, seconds)
    return float(whole), float(fraction)


def sidereal_angle(moment: datetime, times: float | Array) -> Array:
    """GMST θ (rad) at ``moment`` + t (s): the IAU-82 formula of ``sgp4``'s ``gstime``.

    UT1 is taken as UTC (|UT1 − UTC| < 0.9 s: < 66 µrad of θ).
    """
    whole, fraction = julian_date(moment)
    days = np.atleast_1d(np.asarray(times, dtype=float)) / SECONDS_PER_DAY
    return np.array([gstime(whole + (fraction + day)) for day in days.tolist()])


@dataclass(frozen=True)
class TleOrbit:
    """SGP4 on the two lines of a TLE; sim time 0 is ``epoch`` (None: the TLE's own epoch).

    Raises:
        ConfigError: not two lines of 69 characters, a bad checksum or field (the line and
            the reason), or an orbit SGP4 refuses at the epoch (its error message).
    """

    lines: tuple[str, str]
    epoch: datetime | None = None
    satellite: Satrec = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.lines) != 2:
            raise ConfigError(f'tle: needs the two lines of a TLE, got {len(self.lines)}')
        line1, line2 = (line.rstrip() for line in self.lines)
        for number, line in ((1, line1), (2, line2)):
            if len(line) != 69:
                raise ConfigError(f'tle line {number}: needs 69 characters, got {len(line)}: '
                                  f'{line!r}')
        try:
            tle_io.verify_checksum(line1, line2)
            tle_io.twoline2rv(line1, line2, wgs72)  # the format checks of the Python reader
        except ValueError as err:
            raise ConfigError(f'tle: {err}') from err
        object.__setattr__(self, 'lines', (line1, line2))
        object.__setattr__(self, 'satellite', Satrec.twoline2rv(line1, line2, WGS72))
        if self.epoch is None:
            object.__setattr__(self, 'epoch', self.tle_epoch)
        error, _, _ = self.satellite.sgp4(*julian_date(self.start))
        if error:
            raise ConfigError(f'tle: SGP4 refuses the orbit at the epoch {self.start.isoformat()}'
                              f': {SGP4_ERRORS.get(error, error)} (line 2: {line2!r})')

    @property
    def tle_epoch(self) -> datetime:
        """The element set's own epoch, UTC."""
        whole, fraction = self.satellite.jdsatepoch, self.satellite.jdsatepochF
        days = (whole - 2440587.5) + fraction  # Julian date of 1970-01-01T00:00Z
        return datetime(1970, 1, 1, tzinfo=timezone.utc) + timedelta(days=days)

    @property
    def start(self) -> datetime:
        """Sim time 0, UTC."""
        assert self.epoch is not None  # set in __post_init__
        return self.epoch

    def states(self, times: Sequence[float] | Array) -> tuple[Array, Array, Array]:
        """(r, v, error) at sim times t (s).

        TEME position (N, 3) m, velocity (N, 3) m/s and the SGP4 error code of each (0 = good;
        r, v are NaN where it is not).
        """
        whole, fraction = julian_date(self.start)
        days = np.asarray(times, dtype=float) / SECONDS_PER_DAY
        error, r, v = self.satellite.sgp4_array(np.full(days.shape, whole), fraction + days)
        return np.asarray(r) * 1e3, np.asarray(v) * 1e3, np.asarray(error)

    def sidereal_angle(self, times: float | Array) -> Array:
        """GMST θ (rad) at sim times t (s): :func:`sidereal_angle` from :attr:`start`."""
        return sidereal_angle(self.start, times)

    def period(self) -> float:
        """The Kepler period 2π/n of the mean motion, s."""
        return 2.0 * math.pi / float(self.satellite.no_kozai) * 60.0  # no_kozai in rad/min
