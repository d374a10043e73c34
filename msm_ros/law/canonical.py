# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The rigid body in canonical variables (χ, p) and its metriplectic reduction (paper §4).

χ are the paper's Euler angles (Goldstein z-x-z, rad), p their conjugate momenta (N·m·s):
ω = D(χ)χ̇, L = σω = D⁻ᵀp (eq. reduction), H(χ, p) (eq. H.rigidbody.Chi.P), the
Hamiltonian part of eq. 016 and the servo's Δp = D(χ)ᵀτ_servo (eq. MPR), which reduces to
eq. MPdotL exactly; ``dissipation='printed'`` keeps the printed eq021.Delta.p, which does
not. :class:`CanonicalPlant` re-charts before the singularity det D = sin χ₁ = 0.
Derivation, stability of the orbit and errata: docs/physics.md §3 and §6.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from msm_ros.errors import MsmError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.plant import HeldTorqueField, RigidBodyPlant, substeps
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

__all__ = ['EulerSingularityError', 'SINGULAR_SIN', 'RECHART_SIN', 'euler_matrix',
           'euler_matrix_inverse', 'momentum_from_canonical', 'canonical_from_momentum',
           'euler_attitude', 'check_chart', 'orbit', 'CanonicalField', 'CanonicalPlant']


#: |sin χ₁| below which the Euler chart is refused (cond D = 1/|sin χ₁|).
SINGULAR_SIN = 1e-6
#: |sin χ₁| below which :class:`CanonicalPlant` re-charts before the next step.
RECHART_SIN = 0.5
#: Relative finite-difference step of :meth:`CanonicalField.jacobian` (Newton only needs it
#: approximately; the Gauss–Legendre solution itself does not depend on it).
_FD_STEP = 1e-7


class EulerSingularityError(MsmError, ArithmeticError):
    """The Euler-angle chart is singular (sin χ₁ = 0): D(χ) is not invertible."""


def _trig(chi: Array) -> tuple[Array, ...]:
    return np.sin(chi[..., 0]), np.cos(chi[..., 0]), np.sin(chi[..., 2]), np.cos(chi[..., 2])


def euler_matrix(chi: ArrayLike) -> Array:
    """D(χ) with ω = D χ̇ (the matrix below eq. reduction), shape (..., 3, 3)."""
    s1, c1, s3, c3 = _trig(np.asarray(chi, dtype=float))
    zero, one = np.zeros_like(s1), np.ones_like(s1)
    return np.stack([np.stack([c3, s1 * s3, zero], -1), np.stack([-s3, s1 * c3, zero], -1),
                     np.stack([zero, c1, one], -1)], -2)


def euler_matrix_inverse(chi: ArrayLike) -> Array:
    """D(χ)⁻¹ in closed form (det D = sin χ₁; no check, see :func:`check_chart`)."""
    s1, c1, s3, c3 = _trig(np.asarray(chi, dtype=float))
    zero = np.zeros_like(s1)
    return np.stack([np.stack([c3, -s3, zero], -1),
                     np.stack([s3 / s1, c3 / s1, zero], -1),
                     np.stack([-c1 * s3 / s1, -c1 * c3 / s1, np.ones_like(s1)], -1)], -2)


def momentum_from_canonical(chi: ArrayLike, p: ArrayLike) -> Array:
    """Body angular momentum L = D⁻ᵀ p, N·m·s (so ω = σ⁻¹L = A p, eq. reduction)."""
    momentum: Array = np.einsum('...ji,...j->...i', euler_matrix_inverse(chi),
                                np.asarray(p, dtype=float))
    return momentum


def canonical_from_momentum(chi: ArrayLike, momentum: ArrayLike) -> Array:
    """Conjugate momenta p = Dᵀ L."""
    p: Array = np.einsum('...ji,...j->...i', euler_matrix(chi), np.asarray(momentum, dtype=float))
    return p


def euler_attitude(chi: ArrayLike) -> Rotation:
    """Body → reference-frame rotation Rz(χ₂) Rx(χ₁) Rz(χ₃) of the Euler angles χ."""
    chi = np.asarray(chi, dtype=float)
    return Rotation.from_euler('ZXZ', chi[..., [1, 0, 2]])


def check_chart(chi: ArrayLike) -> None:
    """Raise :class:`EulerSingularityError` if |sin χ₁| < ``SINGULAR_SIN``."""
    sine = np.abs(np.sin(np.asarray(chi, dtype=float)[..., 0]))
    if np.any(sine < SINGULAR_SIN):
        raise EulerSingularityError(
            f'Euler chart singular: |sin χ₁| = {float(np.min(sine)):.3e} < {SINGULAR_SIN} '
            '(D(χ) is not invertible at χ₁ = 0 or π); re-chart, see CanonicalPlant')


def orbit(time: ArrayLike, rate: float, inertia: InertiaTensor, *,
          precession_0: float = 0.0) -> Array:
    """The paper's orbit (eqs. 019, 020): χ* = (π/2, Ωt + χ₂(0), 0), p* = (0, I₂Ω, 0).

    Returns the states (χ, p), shape (..., 6); I₂ = σ₂₂ (body axis e₂, rotation rate Ω rad/s).
    """
    time = np.asarray(time, dtype=float)
    state = np.zeros((*time.shape, 6))
    state[..., 0] = np.pi / 2.0
    state[..., 1] = rate * time + precession_0
    state[..., 4] = inertia.matrix[1, 1] * rate
    return state


@dataclass(frozen=True)
class CanonicalField:
    """The canonical system eq022 with Hamiltonian part eq. 016, y = (χ, p), shape (..., 6).

    Args:
        inertia: σ (body frame).
        gain: 2kC' of the servo, s; the dissipation Δp is built from τ_servo(ω).
        torque: an additional held body torque τ, N·m (generalized force Dᵀτ).
        dissipation: ``'derived'`` (Δp = Dᵀτ_servo, reduces to eq. MPdotL) or ``'printed'``
            (eq021.Delta.p as printed, for the tests that show it does not).
    """

    inertia: InertiaTensor
    gain: float = 0.0
    torque: Array = field(default_factory=lambda: np.zeros(3))
    dissipation: Literal['derived', 'printed'] = 'derived'

    def __call__(self, y: Array) -> Array:
        """(χ̇, ṗ) at y = (χ, p), the Hamiltonian part plus Δp."""
        chi, p = y[..., :3], y[..., 3:]
        d_inv = euler_matrix_inverse(chi)
        momentum = np.einsum('...ji,...j->...i', d_inv, p)
        omega = self.inertia.angular_velocity(momentum)
        chi_dot = np.einsum('...ij,...j->...i', d_inv, omega)
        s1, c1, s3, c3 = _trig(chi)
        l1, l2, l3 = momentum[..., 0], momentum[..., 1], momentum[..., 2]
        # ṗ_k = L·(∂D/∂χ_k) χ̇; D does not depend on χ₂ (precession is cyclic).
        p_dot = np.stack([
            chi_dot[..., 1] * (c1 * (l1 * s3 + l2 * c3) - l3 * s1),
            np.zeros_like(s1),
            -chi_dot[..., 0] * (l1 * s3 + l2 * c3) + chi_dot[..., 1] * s1 * (l1 * c3 - l2 * s3),
        ], -1)
        torque = self.torque + self._dissipative_torque(omega)
        p_dot = p_dot + np.einsum('...ji,...j->...i', euler_matrix(chi), torque)
        return np.concatenate([chi_dot, p_dot], axis=-1)

    def _dissipative_torque(self, omega: Array) -> Array:
        """D⁻ᵀΔp: τ_servo (derived) or 2kC'σ(ω²𝟙 − ω⊗ω)σ²ω (printed eq021)."""
        if self.dissipation == 'derived':
            return MetriplecticLaw(self.inertia, self.gain).torque(omega)
        sigma = self.inertia.matrix
        s2w = omega @ sigma @ sigma
        projected = ((omega * omega).sum(-1, keepdims=True) * s2w
                     - (omega * s2w).sum(-1, keepdims=True) * omega)
        torque: Array = self.gain * projected @ sigma
        return torque

    def jacobian(self, y: Array) -> Array:
        """∂f/∂y by central differences (6 × 6), enough for the simplified Newton iteration."""
        steps = _FD_STEP * np.maximum(np.abs(y), 1.0)
        probes = y + np.concatenate([np.diag(steps), -np.diag(steps)])
        values = self(probes)
        jacobian: Array = ((values[:6] - values[6:]) / (2.0 * steps)[:, None]).T
        return jacobian


@dataclass
class CanonicalPlant(RigidBodyPlant):
    """The simulated body integrated in (χ, p) (eq022 with Δp = Dᵀτ), a :class:`RigidBodyPlant`.

    ``momentum`` and ``attitude`` are kept in step with the canonical ``state``; the body
    starts at the identity attitude, in the chart where its Euler angles are (π/2, 0, 0)
    (re-charting: docs/physics.md §3).
    """

    recharts: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        chi = np.array([np.pi / 2.0, 0.0, 0.0])  # D(χ) = 𝟙 here, so p = L
        self.chart = self.attitude * euler_attitude(chi).inv()
        self.state = np.concatenate([chi, canonical_from_momentum(chi, self.momentum)])

    def _rechart(self) -> None:
        """New reference frame R₀ with χ = (π/2, 0, 0) at the current attitude; p = L there."""
        chi = np.array([np.pi / 2.0, 0.0, 0.0])
        self.chart = self.attitude * euler_attitude(chi).inv()
        self.state = np.concatenate([chi, canonical_from_momentum(chi, self.momentum)])
        self.recharts += 1

    def advance(self, torque: ArrayLike, period: float) -> None:
        """Integrate ``period`` s with the body torque τ (N·m) held constant."""
        torque = np.asarray(torque, dtype=float)
        self.work_estimate += float(HeldTorqueField(self.inertia, torque).work_estimate(
            self.momentum, period))
        f = CanonicalField(self.inertia, torque=torque)
        count, h = substeps(period, self.max_step)
        for _ in range(count):
            if abs(np.sin(self.state[0])) < RECHART_SIN:
                self._rechart()
            step = self.method.step(f, self.state, h)
            omegas = self.inertia.angular_velocity(
                momentum_from_canonical(step.stages[:, :3], step.stages[:, 3:]))
            self.servo_work += h * float(self.method.weights @ (omegas @ torque))
            self.state = step.y
            self.momentum = momentum_from_canonical(self.state[:3], self.state[3:])
            self.attitude = self.chart * euler_attitude(self.state[:3])
        self.time += period
