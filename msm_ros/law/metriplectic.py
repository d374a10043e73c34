# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The metriplectic servo-motor (MSM) torque of Materassi & Morrison.

The whole control law is :class:`MetriplecticLaw` (eq. tau.servo.L)::

    τ_servo = 2kC'(L²) [ω² L − (ω·L) ω],   L = σω

``gain`` is 2kC' (s, so that τ is in N·m for ω in rad/s), held constant as in the paper's
examples, or a :mod:`msm_ros.law.casimir` form. τ·ω = 0 keeps H; |L|² moves with the sign of
the gain: > 0 drives L onto the major principal axis, < 0 onto the minor (docs/physics.md).
:func:`servo_torque` is the compiled kernel every path runs (docs/performance.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast, overload

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.jit import jit
from msm_ros.law.casimir import Casimir, ConstantCasimir
from msm_ros.physics.plant import HeldTorqueField
from msm_ros.physics.rigid_body import InertiaTensor, PrincipalAxis, cross, row_dot
from msm_ros.typing import Array

__all__ = ['MetriplecticField', 'MetriplecticLaw', 'servo_torque', 'servo_numbers',
           'servo_torques']



@jit(inline=True, signature='UniTuple(f8, 3)(f8[:, :], f8, f8, f8, f8)')
def servo_torque(matrix: Array, gain: float, u: float, v: float,
                 w: float) -> tuple[float, float, float]:
    """τ_servo = g[ω²L − (ω·L)ω], L = σω (eq. tau.servo.L), N·m, of one ω = (u, v, w), rad/s.

    σ (3, 3), kg·m², body frame; g = 2kC' (s).
    """
    a, b, c = servo_numbers((matrix[0, 0], matrix[0, 1], matrix[0, 2], matrix[1, 0],
                             matrix[1, 1], matrix[1, 2], matrix[2, 0], matrix[2, 1],
                             matrix[2, 2]), gain, u, v, w)
    # float(): Python floats from the interpreted fallback too (σ's entries are numpy's)
    return float(a), float(b), float(c)


@jit(inline=True)
def servo_numbers(sigma: tuple[float, ...], gain: float, u: float, v: float,
                  w: float) -> tuple[float, float, float]:
    """τ_servo = g[ω²L − (ω·L)ω], L = σω (eq. tau.servo.L), N·m, σ as its 9 entries row by row.

    :func:`servo_torque`'s arithmetic, for the compiled lanes; body frame, SI as there.
    """
    a = sigma[0] * u + sigma[1] * v + sigma[2] * w
    b = sigma[3] * u + sigma[4] * v + sigma[5] * w
    c = sigma[6] * u + sigma[7] * v + sigma[8] * w
    square = u * u + v * v + w * w
    along = u * a + v * b + w * c
    return (gain * (square * a - along * u), gain * (square * b - along * v),
            gain * (square * c - along * w))


@jit
def servo_torques(matrix: Array, gain: Array, omega: Array, out: Array) -> None:
    """:func:`servo_torque` of B rows: ω (B, 3) → ``out`` (B, 3).

    σ (B, 3, 3) and g (B,) one per row, or (1, 3, 3) and (1,) for all of them.
    """
    one_matrix, one_gain = matrix.shape[0] == 1, gain.shape[0] == 1
    for row in range(omega.shape[0]):
        out[row, 0], out[row, 1], out[row, 2] = servo_torque(
            matrix[0 if one_matrix else row], gain[0 if one_gain else row], omega[row, 0],
            omega[row, 1], omega[row, 2])


@dataclass(frozen=True)
class MetriplecticLaw:
    """The MSM control law of one body: inertia tensor σ and gain 2kC' → torque (eq. tau.servo.L).

    Every method takes the state first (ω for the torque, L for the rest; body frame, SI) and
    accepts one vector of shape (3,) or a stack (..., 3), except the ``*_floats`` fast paths,
    which take and return Python floats and agree with the numpy path to round-off
    (test/law/test_metriplectic.py).

    Attributes:
        inertia: σ in the body frame, kg·m².
        gain: the paper's 2kC'(L²), s, held constant as in its numerical examples; > 0 drives
            L onto the major principal axis (the paper's L(1)), < 0 onto the minor one, L(3).
        casimir: None (the constant ``gain``), or a Casimir form whose 2kC'(|L|²) the torque
            uses instead (``gain`` is then ignored by the torque); a
            :class:`~msm_ros.law.casimir.ConstantCasimir` is stored as ``gain`` so the
            constant law keeps its float fast path.

    A batch law (B bodies: σ from :meth:`InertiaTensor.principal`, ``gain`` an array of
    shape (B,) or one float) serves :meth:`torque` on ω of shape (B, 3); the rest of the
    methods (targets, rates, Jacobians, the float paths) are one body's.
    """

    inertia: InertiaTensor
    gain: float | Array = 0.0  # or one per body, shape (B,), for a batch law (torque only)
    casimir: Casimir | None = None

    def __post_init__(self) -> None:
        if isinstance(self.casimir, ConstantCasimir):
            object.__setattr__(self, 'gain', self.casimir.gain)
            object.__setattr__(self, 'casimir', None)
        if self.casimir is not None:  # the constant law keeps main's float path, unchecked
            object.__setattr__(self, 'torque_floats', self._torque_floats_casimir)

    @property
    def form(self) -> Casimir:
        """The Casimir this law uses (a :class:`ConstantCasimir` of ``gain`` if constant)."""
        if self.casimir is None:
            return ConstantCasimir(float(self.gain))
        return self.casimir

    def gain_at(self, momentum: ArrayLike) -> Array:
        """2kC'(|L|²) at L, s, shape (...,) (the constant ``gain`` broadcast if constant)."""
        momentum = np.asarray(momentum, dtype=float)
        return self.form.derivative(row_dot(momentum, momentum)[..., 0])

    def torque(self, omega: ArrayLike) -> Array:
        """τ_servo = 2kC'[ω²L − (ω·L)ω] with L = σω (eq. tau.servo.L), N·m.

        ω of shape (3,) or (..., 3); a batch law (σ of :meth:`InertiaTensor.principal`,
        ``gain`` of shape (B,)) takes ω of shape (B, 3), one row per body. Each row through
        :func:`servo_torque`.
        """
        omega = np.asarray(omega, dtype=float)
        rows = np.ascontiguousarray(omega.reshape(-1, 3))
        count = rows.shape[0]
        if self.casimir is None:
            gain = np.asarray(self.gain, dtype=float)
        else:
            gain = self.gain_at(self.inertia.angular_momentum(omega))
        torque = np.empty((count, 3))
        servo_torques(self.inertia.matrix.reshape(-1, 3, 3), gain.reshape(-1), rows, torque)
        return torque.reshape(omega.shape)

    def torque_floats(self, omega: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`torque` of one ω on 3 floats (the controller's per-sample path), N·m.

        This body is the constant gain's; a law with a non-constant Casimir replaces it, per
        instance, by :meth:`_torque_floats_casimir` (so the constant path pays no check per
        sample).
        """
        u, v, w = omega
        gain: float = self.gain  # type: ignore[assignment]  # one body's law: a float
        return servo_torque(self.inertia.matrix, gain, u, v, w)

    def _torque_floats_casimir(self, omega: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`torque_floats` with g = 2kC'(|L|²) of the Casimir form."""
        u, v, w = omega
        a, b, c = self.inertia.angular_momentum_floats(omega)
        gain = cast('Casimir', self.casimir).derivative_float(a * a + b * b + c * c)
        return servo_torque(self.inertia.matrix, gain, u, v, w)

    def torque_of_momentum(self, momentum: ArrayLike) -> Array:
        """τ_servo as a function of L (ω = σ⁻¹L, eq. omegaL), N·m."""
        return self.torque(self.inertia.angular_velocity(momentum))

    def jacobian(self, momentum: Array) -> Array:
        """∂τ_servo/∂L at L, shape (3, 3), 1/s.

        g·[2Lωᵀσ⁻¹ + ω²𝟙 − 2ωωᵀ − (ω·L)σ⁻¹] with g = 2kC'(L²); a non-constant Casimir adds
        2g'(L²)·P Lᵀ, P = ω²L − (ω·L)ω.
        """
        inverse = self.inertia.inverse
        omega = self.inertia.angular_velocity(momentum)
        shape = (2.0 * np.outer(momentum, omega @ inverse) + (omega @ omega) * np.eye(3)
                 - 2.0 * np.outer(omega, omega) - (omega @ momentum) * inverse)
        if self.casimir is None:
            return self.gain * shape
        norm_sq = float(momentum @ momentum)
        projected = (omega @ omega) * momentum - (omega @ momentum) * omega
        return (float(self.casimir.derivative_float(norm_sq)) * shape
                + 2.0 * float(self.casimir.curvature(norm_sq)) * np.outer(projected, momentum))

    def casimir_rate(self, momentum: ArrayLike) -> Array:
        """d|L|²/dt = 2L·τ_servo = 2·2kC'(L²)·(ω²L² − (ω·L)²), N²·m²·s; ≥ 0 where 2kC' > 0."""
        momentum = np.asarray(momentum, dtype=float)
        omega = self.inertia.angular_velocity(momentum)
        gain = self.gain if self.casimir is None else self.gain_at(momentum)
        return 2.0 * gain * (row_dot(omega, omega) * row_dot(momentum, momentum)
                                  - row_dot(omega, momentum) ** 2)[..., 0]

    @property
    def target_axis(self) -> int | None:
        """Index into ``inertia.principal_moments`` (ascending) of the axis the MSM reaches.

        2 (the major axis, the paper's L(1)) for gain > 0, 0 (the minor axis, L(3)) for
        gain < 0, None for 0 (eq. rigidbody.CMS.equilibrium: L(1) and L(3) are the stable
        equilibria). Users read it as :attr:`target`. None for a non-constant Casimir too:
        where it ends depends on H (:func:`msm_ros.law.casimir.selected_sets`).
        """
        if self.casimir is not None:
            return None
        if self.gain > 0.0:
            return 2
        if self.gain < 0.0:
            return 0
        return None

    @property
    def target(self) -> PrincipalAxis | None:
        """The target axis with the paper's name, role and moment; None for gain 0."""
        axis = self.target_axis
        return None if axis is None else self.inertia.principal_axis(axis)

    @overload
    def target_momentum_norm(self, energy: float) -> float | None: ...

    @overload
    def target_momentum_norm(self, energy: ArrayLike) -> Array | float | None: ...

    def target_momentum_norm(self, energy: ArrayLike) -> Array | float | None:
        """|L| = √(2H·I_t) of the state aligned with the target axis at energy H (J), N·m·s.

        The MSM keeps H and moves |L|² monotonically to this value (the energy ellipsoid
        touches the sphere there); None for gain 0.
        """
        axis = self.target_axis
        if axis is None:
            return None
        norm = np.sqrt(2.0 * np.asarray(energy, dtype=float) * self.inertia.principal_moments[axis])
        return float(norm) if norm.ndim == 0 else norm

    def decay_rate(self, momentum_norm: float, *, axis: int | None = None) -> float | None:
        """Linear rate r (1/s) at which the Casimir deficit decays near L(k) with |L| given.

        ``axis`` (index into ascending moments) defaults to the target axis (None for gain 0);
        r < 0 means growth (an unstable equilibrium). With Ω = |L|/I_k and g = 2kC'::

            r = g Ω² Σ_{j≠k} (I_k − I_j)/I_j

        **Derivation** (the one place it is written; :mod:`msm_ros.law.stability`, the
        bag analysis and msm_paper refer here). Linearize eq. MPdotL about L = |L| e_k. The
        Euler part of the Jacobian on the plane ⟂ e_k has trace 0 (eigenvalues ±iν, or a
        saddle at the intermediate axis); the servo part (:meth:`jacobian`) there is
        g Ω² diag((I_j − I_k)/I_j)_{j≠k}. So r = −tr J⊥ (checked against the numeric
        trace, :func:`msm_ros.law.stability.linear_decay_rate`), and the deficit
        2H·I_k − |L|² ∝ (angle to the axis)², conserved by the Euler part, decays as
        exp(−r t); the angle decays at r/2. Averaging the exact dG/dt = −2|g||ω × L|² over
        one precession gives the same r. At fixed H the aligned state has
        |L|² = 2H·I_k (:meth:`target_momentum_norm`), i.e. Ω² = 2H/I_k: for the target
        axis r = |g|(2H/I_t) Σ_{j≠t}|I_t − I_j|/I_j, e.g. gΩ²[(I₁−I₂)/I₂ + (I₁−I₃)/I₃] for
        the major axis of I₁ > I₂ > I₃. The averaging needs r well below the precession
        frequency (paper scenario: r ≈ 0.011 s⁻¹ vs ≈ 0.3 rad/s).
        """
        axis = self.target_axis if axis is None else axis
        if axis is None:
            return None
        moments = self.inertia.principal_moments
        rate = momentum_norm / moments[axis]
        others = np.delete(moments, axis)
        gain = self.form.derivative_float(momentum_norm ** 2)  # 2kC' at that |L|
        return float(gain * rate ** 2 * np.sum((moments[axis] - others) / others))

    def decay_rates(self, energy: ArrayLike) -> Array:
        """:meth:`decay_rate` at the target of each body of a batch law, 1/s.

        For a constant gain of shape (B,), at the aligned |L| = √(2H·I_t) of its energy H (J, shape
        (B,)): 1/s, NaN for a zero gain. The same sum, Σ_j (I_t − I_j)/I_j (its j = t term is 0).
        """
        if self.casimir is not None or self.inertia.batch is None:
            raise ValueError('decay_rates needs a batch law with a constant gain')
        gain = np.asarray(self.gain, dtype=float) * np.ones(self.inertia.batch)
        moments = self.inertia.principal_moments
        axis = np.where(gain > 0.0, 2, 0)
        target = moments[np.arange(moments.shape[0]), axis]
        norm = np.sqrt(2.0 * np.asarray(energy, dtype=float) * target)
        spread = (target[:, None] - moments) / moments
        total = spread[:, 0] + spread[:, 1] + spread[:, 2]
        rates: Array = np.where(gain != 0.0, gain * (norm / target) ** 2 * total, np.nan)
        return rates

    def work_estimate(self, momentum: ArrayLike, period: float) -> Array:
        """Energy change, J, when this law's torque τ_servo(L) is held for ``period`` s from L.

        :meth:`HeldTorqueField.work_estimate` with τ = :meth:`torque_of_momentum`: ½h² τ·ω̇.
        """
        return HeldTorqueField(self.inertia, self.torque_of_momentum(momentum)).work_estimate(
            momentum, period)

    @property
    def field(self) -> MetriplecticField:
        """The continuous closed loop of this law, eq. MPdotL."""
        return MetriplecticField(self)


@dataclass(frozen=True)
class MetriplecticField:
    """The continuous metriplectic system (eq. MPdotL): dL/dt = L × ω + τ_servo(L)."""

    law: MetriplecticLaw

    def __call__(self, momentum: Array) -> Array:
        """dL/dt = L × ω + τ_servo (eq. MPdotL), N·m."""
        inertia = self.law.inertia
        omega = inertia.angular_velocity(momentum)
        return cross(momentum, omega) + self.law.torque(omega)

    def jacobian(self, momentum: Array) -> Array:
        """∂(dL/dt)/∂L, 1/s: Euler's part plus the servo's."""
        return self.law.inertia.euler_jacobian(momentum) + self.law.jacobian(momentum)
