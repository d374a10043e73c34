# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The International Geomagnetic Reference Field (IGRF-14, ``ppigrf``) in Earth-fixed axes.

Contract: :func:`igrf_ecef` gives B (T) at Earth-fixed positions (m, geocentric, ECEF) on a
date; ``ppigrf`` evaluates the spherical-harmonic series (degree 13) in geocentric spherical
components (B_r, B_θ, B_φ), nT, turned here into ECEF axes. :data:`IGRF_VALIDITY` is the span
of the coefficient file (1900 to the end of the secular-variation forecast); dates outside it
raise :class:`~msm_ros.errors.ConfigError`. Validation: docs/physics.md#9-the-space-environment.
"""

from __future__ import annotations

from datetime import datetime, timezone
from functools import cache

import numpy as np

from msm_ros.errors import ConfigError
from msm_ros.typing import Array

__all__ = ['igrf_ecef', 'igrf_validity', 'check_date']


@cache
def igrf_validity() -> tuple[datetime, datetime]:
    """(first, last) date of the IGRF coefficients ``ppigrf`` ships, UTC."""
    from ppigrf.ppigrf import read_shc  # here: ppigrf imports pandas (~0.3 s at start-up)
    g, _ = read_shc()
    first, last = g.index[0].to_pydatetime(), g.index[-1].to_pydatetime()
    return first.replace(tzinfo=timezone.utc), last.replace(tzinfo=timezone.utc)


def check_date(moment: datetime, what: str = 'epoch') -> None:
    """ConfigError when ``moment`` lies outside :func:`igrf_validity`."""
    first, last = igrf_validity()
    if not first <= moment <= last:
        raise ConfigError(f'{what}: {moment.isoformat()} is outside the IGRF-14 validity '
                          f'{first.date()} to {last.date()}')


def igrf_ecef(positions: Array, moment: datetime) -> Array:
    """B (T) in ECEF axes at ECEF positions (m, shape (3,) or (N, 3)) on ``moment`` (UTC)."""
    import ppigrf
    check_date(moment, 'date')
    positions = np.asarray(positions, dtype=float)
    x, y, z = np.atleast_2d(positions).T
    radius = np.sqrt(x * x + y * y + z * z)
    colatitude = np.arccos(z / radius)
    longitude = np.arctan2(y, x)
    naive = moment.astimezone(timezone.utc).replace(tzinfo=None)  # ppigrf: naive UTC
    b_r, b_theta, b_phi = (component[0] * 1e-9 for component in ppigrf.igrf_gc(
        radius / 1e3, np.degrees(colatitude), np.degrees(longitude), naive))
    st, ct = np.sin(colatitude), np.cos(colatitude)
    sp, cp = np.sin(longitude), np.cos(longitude)
    # r̂ = (sθcφ, sθsφ, cθ), θ̂ = (cθcφ, cθsφ, −sθ), φ̂ = (−sφ, cφ, 0)
    field = np.stack([b_r * st * cp + b_theta * ct * cp - b_phi * sp,
                      b_r * st * sp + b_theta * ct * sp + b_phi * cp,
                      b_r * ct - b_theta * st], axis=-1)
    return field.reshape(positions.shape)
