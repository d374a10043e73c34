# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The orbit and its field, tabulated and interpolated: what the simulator samples each period.

Contract: :class:`OrbitTable` gives the inertial position r (m) and field B (T) at sim time
t (s) of an orbit (circular or :class:`~msm_ros.environment.orbit.TleOrbit`, inertial = TEME) in
a field (the tilted dipole or IGRF-14 turned from ECEF by the GMST angle). Both come from
knots ``spacing`` s apart, evaluated a block at a time (ppigrf costs ~0.1 s a call) and
joined by a cubic spline, so a sample costs microseconds. A propagator error stops the orbit:
from the last good knot on :attr:`OrbitTable.stopped` holds the reason and r = B = 0.
Accuracy and cost: docs/physics.md#9-the-space-environment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime, timedelta
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline
from sgp4.api import SGP4_ERRORS

from msm_ros.environment.geomagnetic import DipoleOrbitField
from msm_ros.environment.igrf import check_date, igrf_ecef
from msm_ros.environment.orbit import TleOrbit, sidereal_angle
from msm_ros.errors import ConfigError
from msm_ros.typing import Array

__all__ = ['OrbitTable', 'rotate_z']

#: Knots beyond each end of a block, so the spline's end conditions stay off the block.
_MARGIN = 3


def rotate_z(angles: Array, vectors: Array) -> Array:
    """R_z(θ)v for rows v (N, 3) and angles θ (N,): Earth-fixed → inertial for θ = GMST."""
    c, s = np.cos(angles), np.sin(angles)
    x, y, z = vectors.T
    return np.stack([c * x - s * y, s * x + c * y, z], axis=-1)


@dataclass
class OrbitTable:
    """Position and field along ``orbit`` (TEME/ECI) in ``field_model``, from ``start`` (UTC).

    Raises:
        ConfigError: a date outside IGRF-14 (for ``igrf``) or an orbit that stops before the
            first block is long enough to interpolate.
    """

    orbit: DipoleOrbitField | TleOrbit
    field_model: Literal['dipole', 'igrf']
    dipole: DipoleOrbitField
    start: datetime
    spacing: float = 10.0
    block: int = 600
    stopped: str | None = None
    _spline: CubicSpline | None = field(default=None, repr=False)
    _span: tuple[float, float] = (math.inf, -math.inf)

    def __post_init__(self) -> None:
        if self.field_model == 'igrf':
            check_date(self.start)
        self._tabulate(0.0)
        if self.stopped is not None:
            raise ConfigError(f'tle: {self.stopped}')

    def knots(self, times: Array) -> tuple[Array, Array, Array]:
        """(r, B, error) evaluated directly at sim times (N,).

        r in m and B in T, inertial frame; the SGP4 error code of each (0 for a circular orbit).
        """
        if isinstance(self.orbit, TleOrbit):
            position, _, error = self.orbit.states(times)
        else:
            position, error = self.orbit.position(times), np.zeros(len(times), dtype=int)
        good = error == 0
        b = np.zeros_like(position)
        if self.field_model == 'dipole':
            b[good] = self.dipole.at(position[good], times[good])
        elif np.any(good):
            theta = sidereal_angle(self.start, times[good])
            middle = self.start + timedelta(seconds=float(np.mean(times[good])))
            # one date per block: the secular variation (≲ 200 nT/yr) moves B by < 0.03 nT
            b[good] = rotate_z(theta, igrf_ecef(rotate_z(-theta, position[good]), middle))
        return position, b, error

    def _tabulate(self, time: float) -> None:
        first = math.floor(time / self.spacing) - _MARGIN
        times = (first + np.arange(self.block + 2 * _MARGIN, dtype=float)) * self.spacing
        position, b, error = self.knots(times)
        bad = np.flatnonzero(error)
        usable = len(times) if not len(bad) else int(bad[0])
        if usable < 2 * _MARGIN + 2:
            code = int(error[bad[0]])
            self.stopped = (f'SGP4 stops at t = {times[bad[0]]:.1f} s from the epoch: '
                            f'{SGP4_ERRORS.get(code, code)}')
            return
        self._spline = CubicSpline(times[:usable], np.hstack([position, b])[:usable], axis=0)
        end = times[usable - 1 - _MARGIN] if usable == len(times) else times[usable - 1]
        self._span = (float(times[_MARGIN]), float(end))

    def state(self, time: float) -> tuple[Array, Array]:
        """(r, B) at sim time t (s): inertial m and T, zeros once :attr:`stopped`."""
        if not self._span[0] <= time <= self._span[1] and self.stopped is None:
            self._tabulate(time)
            if self.stopped is None and not self._span[0] <= time <= self._span[1]:
                self.stopped = f'SGP4 stops after t = {self._span[1]:.1f} s from the epoch'
        if self.stopped is not None or self._spline is None:
            return np.zeros(3), np.zeros(3)
        row = self._spline(time)
        return row[:3], row[3:]

    def position(self, time: float) -> Array:
        """Inertial position at sim time t (s), m (zeros once stopped)."""
        return self.state(time)[0]

    def inertial(self, time: float) -> Array:
        """B in the inertial frame at sim time t (s), T (zeros once stopped)."""
        return self.state(time)[1]
