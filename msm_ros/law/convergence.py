# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Convergence of a sampled L(t) series to a principal axis: settling time and decay rate.

Pure helpers on arrays (times in s, body angular momenta in N·m·s), used by
:mod:`msm_ros.apps.paper`, :mod:`msm_ros.analysis.metrics` and the stability tests. The decay is
measured on the Casimir deficit δ = 1 − |L|²/(2H·I_k): Euler's equations conserve both H and
|L|², so δ moves only through the servo and, near L(k), decays as exp(−r t) up to a ripple
at twice the nutation frequency; r is
:meth:`~msm_ros.law.metriplectic.MetriplecticLaw.decay_rate`. The angle goes as √δ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

__all__ = ['alignment_angles', 'casimir_deficit', 'settling_time', 'DecayFit', 'fit_decay']



def alignment_angles(momenta: ArrayLike, inertia: InertiaTensor, axis: int) -> Array:
    """Angle (rad) between L and principal axis ``axis`` for each sample."""
    return inertia.axis_angles(momenta)[..., axis]


def casimir_deficit(momenta: ArrayLike, inertia: InertiaTensor, axis: int) -> Array:
    """δ = 1 − |L|²/(2H·I_k) per sample: 0 on the axis; ≥ 0 for the major axis, ≤ 0 minor."""
    momenta = np.asarray(momenta, dtype=float)
    target = 2.0 * inertia.hamiltonian(momenta) * inertia.principal_moments[axis]
    deficit: Array = 1.0 - np.einsum('...i,...i->...', momenta, momenta) / target
    return deficit


def settling_time(times: ArrayLike, values: ArrayLike, threshold: float) -> float | None:
    """First time after which ``values`` stay strictly below ``threshold``.

    None if the last sample is not below it (a sample equal to the threshold has not
    settled).
    """
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    above = np.flatnonzero(values >= threshold)
    if above.size == 0:
        return float(times[0])
    if above[-1] == values.size - 1:
        return None
    return float(times[above[-1] + 1])


@dataclass(frozen=True)
class DecayFit:
    """A fitted exponential decay: rate r (1/s) over the samples from ``start`` to ``end`` (s)."""

    rate: float
    start: float
    end: float


def fit_decay(times: ArrayLike, deficit: ArrayLike, *, upper: float = 1e-3,
              lower: float = 1e-10) -> DecayFit | None:
    """Least-squares rate r of |δ| ∝ exp(−r t) over the samples with lower ≤ |δ| < upper.

    ``upper`` keeps the fit in the linear regime (δ = 1e-3 is about 2° off a well-separated
    axis), ``lower`` above the round-off floor. Only the span after which |δ| stays below
    ``upper`` (:func:`settling_time`) is used. None if fewer than 10 samples qualify.
    """
    times, size = np.asarray(times, dtype=float), np.abs(np.asarray(deficit, dtype=float))
    start = settling_time(times, size, upper)
    if start is None:
        return None
    mask = (times >= start) & (size >= lower)
    if np.count_nonzero(mask) < 10:
        return None
    slope = np.polyfit(times[mask], np.log(size[mask]), 1)[0]
    return DecayFit(float(-slope), float(times[mask][0]), float(times[mask][-1]))
