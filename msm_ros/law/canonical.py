# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The unreduced rigid body in canonical variables (χ, p) and its metriplectic reduction (paper §4).

χ = (χ₁, χ₂, χ₃) are the paper's Euler angles (Goldstein z-x-z: nutation θ, precession φ,
spin ψ; rad) and p their conjugate momenta (N·m·s). The body angular velocity is
ω = D(χ) χ̇ with (eq. reduction and the matrix below it)

    D(χ) = [[cos χ₃, sin χ₁ sin χ₃, 0], [−sin χ₃, sin χ₁ cos χ₃, 0], [0, cos χ₁, 1]],
    A(χ) = σ⁻¹ (D⁻¹)ᵀ,   ω = A p,   L = σω = D⁻ᵀ p,   p = Dᵀ L.

The attitude (body → inertial) is R = R₀ · Rz(χ₂) Rx(χ₁) Rz(χ₃) (scipy ``'ZXZ'`` with angles
(χ₂, χ₁, χ₃)); R₀ is the chart, see below. H(χ, p) = ½ pᵀ Aᵀσ A p (eq. H.rigidbody.Chi.P) and
the Hamiltonian part of eq. 016 is χ̇ = ∂H/∂p = D⁻¹ω, ṗ_k = −∂H/∂χ_k = L·(∂D/∂χ_k) χ̇.

**Δp, derived** (eq. MPR). Since L = D⁻ᵀp, dL/dt = d(D⁻ᵀ)/dt p + D⁻ᵀ ṗ; the Hamiltonian terms
give Euler's L × ω, so a term Δp in ṗ adds D⁻ᵀΔp to dL/dt. Eq. MPdotL asks for
D⁻ᵀΔp = τ_servo = 2ζC' Γ L (eq. Gamma.Rigidbody.01, tau.servo.L), hence

    Δp = D(χ)ᵀ τ_servo(ω) = 2ζC' A⁻¹ σ⁻¹ Γ σ A p        (A⁻¹σ⁻¹ = Dᵀ),

the generalized force of the servo torque (virtual work τ·ω δt = (Dᵀτ)·δχ). It reduces to
eq. MPdotL exactly, conserves H (χ̇·Δp = ω·τ_servo = 0) and vanishes on the orbit
χ* = (π/2, Ωt + χ₂(0), 0), p* = (0, I₂Ω, 0) (eqs. 019, 020), where τ_servo(Ωe₂) = 0.

**The printed eq021.Delta.p does not reduce as printed.** It reads Δp = 2ζC' A⁻¹ Γ σ² A p,
i.e. D⁻ᵀΔp = 2kC' σ(ω²𝟙 − ω⊗ω)σ²ω ≠ τ_servo unless σ ∝ 𝟙: it applies Γ to ∂C/∂ω = 2C'σ²ω
but drops the two factors σ⁻¹ of ∂/∂L = σ⁻¹∂/∂ω on either side of Γ. It also breaks the
energy degeneracy: ω·σΓσ²ω ≠ 0, so H is not conserved. It vanishes on the orbit too, which
is why the paper's orbit argument holds for both. Its linearization is exactly eq023 (the
dissipative entries 2β(I₁²−I₂²)Ω², 2β(I₃²−I₂²)Ω², 2βI₂(I₁²−I₂²)Ω³ come from σ²), see
:mod:`msm_ros.law.stability`; the derived Δp gives 2β(I₁−I₂)Ω²/I₁ and 2β(I₃−I₂)Ω²/I₃ instead.
Both printed and derived forms are available (``dissipation='printed'``) so the tests show
the printed one failing the reduction check.

**Singularity.** det D = sin χ₁: the chart fails at χ₁ ∈ {0, π}. :func:`check_chart` raises
:class:`EulerSingularityError` when |sin χ₁| < ``SINGULAR_SIN``. :class:`CanonicalPlant` never
gets there: before each step with |sin χ₁| < ``RECHART_SIN`` it re-charts, i.e. it picks a
new reference frame R₀ in which the current attitude has χ = (π/2, 0, 0) and sets p = DᵀL
there (D = 𝟙). The dynamics do not depend on R₀ (H and Δp involve only the body frame),
so re-charting changes coordinates, not the motion.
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
    (see the module docstring on re-charting).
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
