# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Linear stability of the MSM: the reduced equilibria L(1), L(2), L(3) and the canonical orbit.

Reduced system (eq. MPdotL): L(k) is asymptotically stable iff k is the target axis of the
gain's sign, and the Casimir deficit decays near it at the rate r of
:meth:`~msm_ros.law.metriplectic.MetriplecticLaw.decay_rate` (:func:`linear_decay_rate`
checks it numerically). A non-constant Casimir selects a polhode (:func:`polhode_decay_rate`).
Canonical orbit (eq023): the transverse block of the linearized eq022, and the printed eq023
(:func:`eq023_matrix`). Derivation and tables: docs/physics.md §4.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.law.canonical import CanonicalField, orbit
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.rigid_body import InertiaTensor, cross
from msm_ros.typing import Array

__all__ = ['equilibrium', 'reduced_jacobian', 'transverse_jacobian', 'transverse_eigenvalues',
           'is_stable', 'stable_axes', 'linear_decay_rate', 'orbit_jacobian',
           'orbit_transverse_block', 'eq023_matrix', 'ORBIT_TRANSVERSE', 'polhode_decay_rate']


#: Indices of (δχ₁, δχ₃, δp₁, δp₃) in the canonical state (χ₁, χ₂, χ₃, p₁, p₂, p₃).
ORBIT_TRANSVERSE = [0, 2, 3, 5]


def equilibrium(momentum_norm: float, inertia: InertiaTensor, axis: int) -> Array:
    """L(k) = |L| times principal axis ``axis`` (index into ascending moments), N·m·s."""
    return momentum_norm * inertia.principal_axes[:, axis]


def reduced_jacobian(momentum_norm: float, law: MetriplecticLaw, axis: int) -> Array:
    """∂(dL/dt)/∂L of eq. MPdotL at L(k), shape (3, 3), 1/s."""
    return law.field.jacobian(equilibrium(momentum_norm, law.inertia, axis))


def transverse_jacobian(momentum_norm: float, law: MetriplecticLaw, axis: int) -> Array:
    """J restricted to the plane ⟂ the axis, in the other two principal axes (2 × 2)."""
    others = law.inertia.principal_axes[:, [j for j in range(3) if j != axis]]
    transverse: Array = others.T @ reduced_jacobian(momentum_norm, law, axis) @ others
    return transverse


def transverse_eigenvalues(momentum_norm: float, law: MetriplecticLaw,
                           axis: int) -> NDArray[np.inexact[Any]]:
    """The two eigenvalues of J off the line of equilibria, 1/s.

    A real array when both are real, as numpy's ``eigvals`` returns them.
    """
    return np.linalg.eigvals(transverse_jacobian(momentum_norm, law, axis))


def is_stable(momentum_norm: float, law: MetriplecticLaw, axis: int) -> bool:
    """Asymptotic stability of L(k) transversally to the line of equilibria."""
    return bool(np.max(transverse_eigenvalues(momentum_norm, law, axis).real) < 0.0)


def stable_axes(law: MetriplecticLaw, *, momentum_norm: float = 1.0) -> list[int]:
    """Principal axes (ascending moments) whose equilibria are asymptotically stable."""
    return [k for k in range(3) if is_stable(momentum_norm, law, k)]


def linear_decay_rate(momentum_norm: float, law: MetriplecticLaw, axis: int) -> float:
    """Decay rate of the Casimir deficit near L(k): −tr J⊥ = −2 Re λ, 1/s (> 0 if stable).

    The numeric counterpart of the closed form :meth:`MetriplecticLaw.decay_rate`.
    """
    return float(-np.trace(transverse_jacobian(momentum_norm, law, axis)))


def polhode_decay_rate(law: MetriplecticLaw, momentum: ArrayLike, *, duration: float = 200.0,
                       step: float = 0.05) -> float:
    """R = −2·2kC''(|L|²)·⟨|ω × L|²⟩ of the polhode through L (N·m·s), 1/s; > 0 attracting.

    The mean is taken over ``duration`` s of the torque-free motion from L (docs/physics.md §7). For
    L on a root of 2kC' this is the linear rate of the deficit |L|² − L_ref².
    """
    momentum = np.asarray(momentum, dtype=float)
    free = MetriplecticLaw(law.inertia, 0.0).field
    method = GaussLegendre()
    total, count = 0.0, int(round(duration / step))
    state = momentum
    for _ in range(count):
        state = method.step(free, state, step).y
        lever = cross(state, law.inertia.angular_velocity(state))
        total += float(lever @ lever)
    norm_sq = float(momentum @ momentum)
    return -2.0 * float(law.form.curvature(norm_sq)) * total / count


def orbit_jacobian(rate: float, law: MetriplecticLaw, *,
                   dissipation: Literal['derived', 'printed'] = 'derived') -> Array:
    """6 × 6 Jacobian of eq022 on the orbit (χ*, p*) (eqs. 019, 020) of rate Ω, 1/s or so."""
    field = CanonicalField(law.inertia, float(law.gain), dissipation=dissipation)
    return field.jacobian(orbit(0.0, rate, law.inertia))


def orbit_transverse_block(jacobian: Array) -> Array:
    """The (δχ₁, δχ₃, δp₁, δp₃) block of a 6 × 6 orbit Jacobian, in eq023's order."""
    return jacobian[np.ix_(ORBIT_TRANSVERSE, ORBIT_TRANSVERSE)]


def eq023_matrix(moments: Array, beta: float, rate: float) -> Array:
    """The paper's eq023 as printed, on (δχ₁, δχ₃, δp₁, δp₃); β = kC', Ω = ``rate``."""
    i1, i2, i3 = moments
    w = rate
    return np.array([
        [0.0, -(i1 - i2) * w / i1, 1.0 / i1, 0.0],
        [w, 0.0, 0.0, 1.0 / i3],
        [i2 * w ** 2, 2 * beta * i2 * (i1 ** 2 - i2 ** 2) * w ** 3,
         2 * beta * (i1 ** 2 - i2 ** 2) * w ** 2, w],
        [0.0, i2 * (i1 - i2) * w ** 2 / i1, (i1 - i2) * w / i1,
         2 * beta * (i3 ** 2 - i2 ** 2) * w ** 2],
    ])
