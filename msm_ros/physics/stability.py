"""Linear stability of the MSM: the reduced equilibria L(1), L(2), L(3) and the canonical orbit.

**Reduced system** (eq. MPdotL). Every L on a principal axis e_k is an equilibrium; along
e_k itself the Jacobian J has a zero eigenvalue (|L| is free), and J maps the plane ⟂ e_k
into itself. With Ω = |L|/I_k and g = 2kC', the servo part of J there is
g Ω² diag((I_j − I_k)/I_j)_{j≠k} and the Euler part has eigenvalues ±iν with
ν² = Ω²(I_k − I_i)(I_k − I_j)/(I_i I_j) (k major or minor) or a real saddle (k intermediate).
So L(k) is asymptotically stable iff k is the major axis and g > 0 or the minor axis and
g < 0 (:func:`msm_ros.physics.metriplectic.target_axis`). Near it the Casimir deficit
2H·I_k − |L|² ∝ (misalignment angle)² is conserved by the Euler part and decays at

    r = −tr J⊥ = g Ω² Σ_{j≠k} (I_k − I_j)/I_j,

e.g. r = gΩ²[(I₁−I₂)/I₂ + (I₁−I₃)/I₃] for the major axis of I₁ > I₂ > I₃ (the angle itself
decays at r/2, the real part of the complex pair).

**Canonical orbit** (eq023). On χ* = (π/2, Ωt + χ₂(0), 0), p* = (0, I₂Ω, 0) the linearization
of eq022 does not depend on t (χ₂ is cyclic). (δχ₂, δp₂) decouple with zero eigenvalues,
as the paper says. The remaining (δχ₁, δχ₃, δp₁, δp₃) block has, with the derived Δp,
the transverse eigenvalues of the reduced J at L(2) plus a neutral pair ±iΩ: tilting the
rotation axis in space gives a neighbouring uniform rotation, not a decaying one. So
perturbations of ω decay (axis 2 the target axis) or grow (otherwise); the cylinder attracts
ω but is only neutrally stable in the direction of L in space.
The printed eq023 differs from this block in two ways, shown by :func:`eq023_matrix`:
its dissipative entries are those of the printed eq021.Delta.p (σ² where σ⁻¹ and σ belong,
see :mod:`msm_ros.physics.canonical`), and the Hamiltonian entries of δṗ₁ have the wrong sign
(it should read δṗ₁ = −I₂Ω²δχ₁ − Ωδp₃ + …). With it, the paper's own claim fails: for
I₂ the major axis and β > 0 eq023 has an eigenvalue with positive real part.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from msm_ros.physics.canonical import CanonicalField, orbit
from msm_ros.physics.metriplectic import MetriplecticField, target_axis
from msm_ros.physics.rigid_body import InertiaTensor

__all__ = ['equilibrium', 'reduced_jacobian', 'transverse_jacobian', 'transverse_eigenvalues',
           'is_stable', 'stable_axes', 'linear_decay_rate', 'predicted_decay_rate',
           'orbit_jacobian', 'orbit_transverse_block', 'eq023_matrix', 'ORBIT_TRANSVERSE']

Array = NDArray[np.float64]

#: Indices of (δχ₁, δχ₃, δp₁, δp₃) in the canonical state (χ₁, χ₂, χ₃, p₁, p₂, p₃).
ORBIT_TRANSVERSE = [0, 2, 3, 5]


def equilibrium(inertia: InertiaTensor, axis: int, momentum_norm: float) -> Array:
    """L(k) = |L| times principal axis ``axis`` (index into ascending moments), N·m·s."""
    return momentum_norm * inertia.principal_axes[:, axis]


def reduced_jacobian(inertia: InertiaTensor, gain: float, axis: int,
                     momentum_norm: float) -> Array:
    """∂(dL/dt)/∂L of eq. MPdotL at L(k), shape (3, 3), 1/s."""
    return MetriplecticField(inertia, gain).jacobian(equilibrium(inertia, axis, momentum_norm))


def transverse_jacobian(inertia: InertiaTensor, gain: float, axis: int,
                        momentum_norm: float) -> Array:
    """J restricted to the plane ⟂ the axis, in the other two principal axes (2 × 2)."""
    others = inertia.principal_axes[:, [j for j in range(3) if j != axis]]
    return others.T @ reduced_jacobian(inertia, gain, axis, momentum_norm) @ others


def transverse_eigenvalues(inertia: InertiaTensor, gain: float, axis: int,
                           momentum_norm: float) -> NDArray[np.complex128]:
    """The two eigenvalues of J off the line of equilibria, 1/s."""
    return np.linalg.eigvals(transverse_jacobian(inertia, gain, axis, momentum_norm))


def is_stable(inertia: InertiaTensor, gain: float, axis: int, momentum_norm: float) -> bool:
    """Asymptotic stability of L(k) transversally to the line of equilibria."""
    return bool(np.max(transverse_eigenvalues(inertia, gain, axis, momentum_norm).real) < 0.0)


def stable_axes(inertia: InertiaTensor, gain: float, momentum_norm: float = 1.0) -> list[int]:
    """Principal axes (ascending moments) whose equilibria are asymptotically stable."""
    return [k for k in range(3) if is_stable(inertia, gain, k, momentum_norm)]


def linear_decay_rate(inertia: InertiaTensor, gain: float, axis: int,
                      momentum_norm: float) -> float:
    """Decay rate of the Casimir deficit near L(k): −tr J⊥ = −2 Re λ, 1/s (> 0 if stable)."""
    return float(-np.trace(transverse_jacobian(inertia, gain, axis, momentum_norm)))


def predicted_decay_rate(inertia: InertiaTensor, gain: float, axis: int | None = None,
                         momentum_norm: float = 1.0) -> float:
    """The closed form r = g Ω² Σ_{j≠k}(I_k − I_j)/I_j with Ω = |L|/I_k, 1/s.

    ``axis`` defaults to the target axis of the gain; ``momentum_norm`` is the final |L|
    (√(2H₀·I_k) for the continuous law).
    """
    axis = target_axis(inertia, gain) if axis is None else axis
    moments = inertia.principal_moments
    rate = momentum_norm / moments[axis]
    others = np.delete(moments, axis)
    return float(gain * rate ** 2 * np.sum((moments[axis] - others) / others))


def orbit_jacobian(inertia: InertiaTensor, gain: float, rate: float,
                   dissipation: Literal['derived', 'printed'] = 'derived') -> Array:
    """6 × 6 Jacobian of eq022 on the orbit (χ*, p*) (eqs. 019, 020), 1/s or so."""
    field = CanonicalField(inertia, gain, dissipation=dissipation)
    return field.jacobian(orbit(inertia, rate, 0.0))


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
