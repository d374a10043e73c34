"""The metriplectic servo-motor (MSM) torque of Materassi & Morrison.

The whole control law is :func:`metriplectic_torque` (eq. tau.servo.L)::

    τ_servo = 2kC'(L²) [ω² L − (ω·L) ω],   L = σω

``gain`` is the paper's 2kC'(L²), held constant as in its numerical examples; with ω in
rad/s and L in N·m·s it carries units of seconds so that τ is in N·m. τ·ω = 0, so the
servo does no work and H is conserved, while d|L|²/dt = 2·gain·(ω²L² − (ω·L)²) has the
sign of the gain: a positive gain drives L onto the major principal axis (the largest |L|
at fixed H), a negative one onto the minor axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.physics.rigid_body import InertiaTensor, cross

__all__ = [
    'metriplectic_torque', 'metriplectic_torque_floats', 'metriplectic_torque_jacobian',
    'casimir_rate', 'target_axis', 'held_torque_work_estimate', 'HeldTorqueField',
    'MetriplecticField', 'MetriplecticLaw',
]

Vector = NDArray[np.float64]


def _dot(a: Vector, b: Vector) -> Vector:
    return (a * b).sum(axis=-1, keepdims=True)


def metriplectic_torque(omega: ArrayLike, inertia: InertiaTensor, gain: float) -> Vector:
    """τ_servo = 2kC'[ω²L − (ω·L)ω] with L = σω (eq. tau.servo.L), N·m.

    Args:
        omega: body angular velocity ω, rad/s, shape (3,) or (..., 3).
        inertia: the body's inertia tensor σ.
        gain: 2kC'(L²), s; its sign picks the major (> 0) or minor (< 0) axis.
    """
    omega = np.asarray(omega, dtype=float)
    momentum = inertia.angular_momentum(omega)
    return gain * (_dot(omega, omega) * momentum - _dot(omega, momentum) * omega)


def metriplectic_torque_floats(omega: Sequence[float], inertia: InertiaTensor,
                               gain: float) -> tuple[float, float, float]:
    """:func:`metriplectic_torque` of one ω as 3 Python floats (eq. tau.servo.L), N·m.

    The controller's per-sample path: on a 3-vector, ~10× cheaper than the numpy calls.
    """
    u, v, w = omega
    a, b, c = inertia.angular_momentum_floats(omega)
    square = u * u + v * v + w * w
    along = u * a + v * b + w * c
    return gain * (square * a - along * u), gain * (square * b - along * v), \
        gain * (square * c - along * w)


def metriplectic_torque_jacobian(momentum: Vector, inertia: InertiaTensor,
                                 gain: float) -> Vector:
    """∂τ_servo/∂L at L, shape (3, 3): gain·[2Lωᵀσ⁻¹ + ω²𝟙 − 2ωωᵀ − (ω·L)σ⁻¹]."""
    omega = inertia.angular_velocity(momentum)
    return gain * (2.0 * np.outer(momentum, omega @ inertia.inverse)
                   + (omega @ omega) * np.eye(3) - 2.0 * np.outer(omega, omega)
                   - (omega @ momentum) * inertia.inverse)


def casimir_rate(momentum: ArrayLike, inertia: InertiaTensor, gain: float) -> Vector:
    """d|L|²/dt = 2L·τ_servo = 2·gain·(ω²L² − (ω·L)²), N²·m²·s; ≥ 0 for gain > 0."""
    momentum = np.asarray(momentum, dtype=float)
    omega = inertia.angular_velocity(momentum)
    return 2.0 * gain * (_dot(omega, omega) * _dot(momentum, momentum)
                         - _dot(omega, momentum) ** 2)[..., 0]


def target_axis(inertia: InertiaTensor, gain: float) -> int | None:
    """Index into ``inertia.principal_moments`` of the axis the MSM converges to.

    The major axis (largest moment) for gain > 0, the minor axis for gain < 0, None for 0
    (eq. rigidbody.CMS.equilibrium: L(1) and L(3) are the stable equilibria).
    """
    if gain > 0.0:
        return 2
    if gain < 0.0:
        return 0
    return None


def held_torque_work_estimate(momentum: ArrayLike, torque: ArrayLike, inertia: InertiaTensor,
                              period: float) -> Vector:
    """Leading-order energy change, J, when τ is held for ``period`` s from state L.

    Zero-order hold: ΔH = τ·∫ω dt = τ·(ω h + ½h² dω/dt + …); the first term vanishes because
    τ·ω(t_k) = 0, leaving ½h² τ·σ⁻¹(L × ω + τ). Summed over a run it predicts the sampled-data
    energy drift, which is first order in h.
    """
    momentum = np.asarray(momentum, dtype=float)
    torque = np.asarray(torque, dtype=float)
    omega_dot = inertia.angular_velocity(inertia.euler_rhs(momentum, torque))
    return 0.5 * period ** 2 * _dot(torque, omega_dot)[..., 0]


@dataclass(frozen=True)
class HeldTorqueField:
    """Euler's equations dL/dt = L × σ⁻¹L + τ with τ (N·m) held constant (zero-order hold)."""

    inertia: InertiaTensor
    torque: ArrayLike

    def __call__(self, momentum: Vector) -> Vector:
        return self.inertia.euler_rhs(momentum, self.torque)

    def evaluate(self, momentum: Sequence[float]) -> tuple[float, float, float]:
        """The same field on Python floats (``GaussLegendre.step_floats``)."""
        return self.inertia.euler_rhs_floats(momentum, self.torque_floats)

    def work_estimate(self, momentum: Sequence[float], period: float) -> float:
        """:func:`held_torque_work_estimate` of one state on floats: ½h² τ·σ⁻¹(L × ω + τ), J."""
        t = self.torque_floats
        a, b, c = self.inertia.angular_velocity_floats(self.evaluate(momentum))
        return 0.5 * period ** 2 * (t[0] * a + t[1] * b + t[2] * c)

    @cached_property
    def torque_floats(self) -> tuple[float, float, float]:
        """τ as 3 Python floats."""
        return tuple(map(float, self.torque))

    def jacobian(self, momentum: Vector) -> Vector:
        return self.inertia.euler_jacobian(momentum)


@dataclass(frozen=True)
class MetriplecticField:
    """The continuous metriplectic system (eq. MPdotL): dL/dt = L × ω + τ_servo(L)."""

    inertia: InertiaTensor
    gain: float

    def __call__(self, momentum: Vector) -> Vector:
        omega = self.inertia.angular_velocity(momentum)
        return cross(momentum, omega) + metriplectic_torque(omega, self.inertia, self.gain)

    def jacobian(self, momentum: Vector) -> Vector:
        return (self.inertia.euler_jacobian(momentum)
                + metriplectic_torque_jacobian(momentum, self.inertia, self.gain))


@dataclass(frozen=True)
class MetriplecticLaw:
    """The MSM control law of one body: inertia tensor σ and gain 2kC' → torque (eq. tau.servo.L).

    Every method takes the state first (ω for the torque, L for the rest; body frame, SI) and
    accepts one vector of shape (3,) or a stack (..., 3), except the ``*_floats`` fast paths,
    which take and return 3 Python floats and must agree with the numpy path to round-off.

    Attributes:
        inertia: σ in the body frame, kg·m².
        gain: the paper's 2kC'(L²), s, held constant as in its numerical examples; > 0 drives
            L onto the major principal axis (the paper's L(1)), < 0 onto the minor one, L(3).
    """

    inertia: InertiaTensor
    gain: float

    def torque(self, omega: ArrayLike) -> Vector:
        """τ_servo = 2kC'[ω²L − (ω·L)ω] with L = σω (eq. tau.servo.L), N·m."""
        omega = np.asarray(omega, dtype=float)
        momentum = self.inertia.angular_momentum(omega)
        return self.gain * (_dot(omega, omega) * momentum - _dot(omega, momentum) * omega)

    def torque_floats(self, omega: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`torque` of one ω on 3 Python floats (the controller's per-sample path), N·m.

        On a 3-vector this is ~10× cheaper than the numpy calls.
        """
        u, v, w = omega
        a, b, c = self.inertia.angular_momentum_floats(omega)
        square = u * u + v * v + w * w
        along = u * a + v * b + w * c
        g = self.gain
        return g * (square * a - along * u), g * (square * b - along * v), \
            g * (square * c - along * w)

    def torque_of_momentum(self, momentum: ArrayLike) -> Vector:
        """τ_servo as a function of L (ω = σ⁻¹L, eq. omegaL), N·m."""
        return self.torque(self.inertia.angular_velocity(momentum))

    def jacobian(self, momentum: Vector) -> Vector:
        """∂τ_servo/∂L at L, shape (3, 3): gain·[2Lωᵀσ⁻¹ + ω²𝟙 − 2ωωᵀ − (ω·L)σ⁻¹], 1/s."""
        inverse = self.inertia.inverse
        omega = self.inertia.angular_velocity(momentum)
        return self.gain * (2.0 * np.outer(momentum, omega @ inverse)
                            + (omega @ omega) * np.eye(3) - 2.0 * np.outer(omega, omega)
                            - (omega @ momentum) * inverse)

    def casimir_rate(self, momentum: ArrayLike) -> Vector:
        """d|L|²/dt = 2L·τ_servo = 2·gain·(ω²L² − (ω·L)²), N²·m²·s; ≥ 0 for gain > 0."""
        momentum = np.asarray(momentum, dtype=float)
        omega = self.inertia.angular_velocity(momentum)
        return 2.0 * self.gain * (_dot(omega, omega) * _dot(momentum, momentum)
                                  - _dot(omega, momentum) ** 2)[..., 0]

    @property
    def target_axis(self) -> int | None:
        """Index into ``inertia.principal_moments`` (ascending) of the axis the MSM reaches.

        2 (the major axis, the paper's L(1)) for gain > 0, 0 (the minor axis, L(3)) for
        gain < 0, None for 0 (eq. rigidbody.CMS.equilibrium: L(1) and L(3) are the stable
        equilibria).
        """
        if self.gain > 0.0:
            return 2
        if self.gain < 0.0:
            return 0
        return None

    def work_estimate(self, momentum: ArrayLike, torque: ArrayLike, period: float) -> Vector:
        """Leading-order energy change, J, when τ is held for ``period`` s from state L.

        Zero-order hold: ΔH = τ·∫ω dt = τ·(ω h + ½h² dω/dt + …); the first term vanishes
        because τ·ω(t_k) = 0, leaving ½h² τ·σ⁻¹(L × ω + τ). Summed over a run it predicts
        the sampled-data energy drift, which is first order in h.
        """
        torque = np.asarray(torque, dtype=float)
        omega_dot = self.inertia.angular_velocity(self.inertia.euler_rhs(momentum, torque))
        return 0.5 * period ** 2 * _dot(torque, omega_dot)[..., 0]
