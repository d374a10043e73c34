"""Convergence of a sampled L(t) series to a principal axis: alignment time and decay rate.

Pure helpers on arrays (times in s, body angular momenta in N·m·s), used by
:mod:`msm_ros.apps.paper` and the stability tests. The decay is measured on the Casimir deficit
δ = 1 − |L|²/(2H·I_k): Euler's equations conserve both H and |L|², so δ moves only through
the servo and, near L(k), decays as exp(−r t) up to a ripple at twice the nutation frequency
(:func:`msm_ros.physics.stability.linear_decay_rate`); the angle to the axis goes as √δ.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.physics.rigid_body import InertiaTensor

__all__ = ['alignment_angles', 'casimir_deficit', 'time_to_align', 'fitted_decay_rate']

Array = NDArray[np.float64]


def alignment_angles(momenta: ArrayLike, inertia: InertiaTensor, axis: int) -> Array:
    """Angle (rad) between L and principal axis ``axis`` for each sample."""
    return inertia.axis_angles(momenta)[..., axis]


def casimir_deficit(momenta: ArrayLike, inertia: InertiaTensor, axis: int) -> Array:
    """δ = 1 − |L|²/(2H·I_k) per sample: 0 on the axis; ≥ 0 for the major axis, ≤ 0 minor."""
    momenta = np.asarray(momenta, dtype=float)
    target = 2.0 * inertia.hamiltonian(momenta) * inertia.principal_moments[axis]
    return 1.0 - np.einsum('...i,...i->...', momenta, momenta) / target


def time_to_align(times: ArrayLike, angles: ArrayLike, threshold: float) -> float | None:
    """First time after which the angle stays ≤ ``threshold`` (same units); None if never."""
    times, angles = np.asarray(times, dtype=float), np.asarray(angles, dtype=float)
    above = np.flatnonzero(angles > threshold)
    if above.size == 0:
        return float(times[0])
    if above[-1] == angles.size - 1:
        return None
    return float(times[above[-1] + 1])


def fitted_decay_rate(times: ArrayLike, deficit: ArrayLike, upper: float = 1e-3,
                      lower: float = 1e-10) -> float | None:
    """Least-squares rate r (1/s) of |δ| ∝ exp(−r t) over the samples with lower ≤ |δ| ≤ upper.

    ``upper`` keeps the fit in the linear regime (δ = 1e-3 is about 2° off a well-separated
    axis), ``lower`` above the round-off floor. Only the span after the last sample above
    ``upper`` is used. None if fewer than 10 samples qualify.
    """
    times, size = np.asarray(times, dtype=float), np.abs(np.asarray(deficit, dtype=float))
    start = np.flatnonzero(size > upper)
    start = start[-1] + 1 if start.size else 0
    mask = np.zeros(size.shape, dtype=bool)
    mask[start:] = size[start:] >= lower
    if np.count_nonzero(mask) < 10:
        return None
    slope = np.polyfit(times[mask], np.log(size[mask]), 1)[0]
    return float(-slope)
