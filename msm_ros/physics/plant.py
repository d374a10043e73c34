# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulated plant: a free rigid body under a torque held over each control period.

:class:`RigidBodyPlant` advances L (eq. MPdotL with the servo term replaced by the applied,
held torque) with Gauss–Legendre steps and the attitude with the Magnus increment, and keeps
an exact energy audit (H(t+h) − H(t) = h Σ b_i τ·ω(Y_i), so ``servo_work`` accounts for
every joule). Its step loop runs on Python floats where the field allows;
:class:`RigidBodyBatch` is the same plant for B bodies at once, with the same bits for a
batch of one. See docs/physics.md#the-model.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from msm_ros.physics.attitude import (
    Quaternion,
    compose,
    compose_batch,
    gauss2_from_collocation,
    magnus_quaternion,
    magnus_quaternions,
)
from msm_ros.physics.integrators import FloatField, FloatStep, GaussLegendre, VectorField
from msm_ros.physics.rigid_body import InertiaTensor, as_vector3, row_dot
from msm_ros.typing import Array

__all__ = ['HeldTorqueField', 'RigidBodyPlant', 'RigidBodyBatch', 'substeps']



@dataclass(frozen=True)
class HeldTorqueField:
    """Euler's equations dL/dt = L × σ⁻¹L + τ with τ (N·m) held constant (zero-order hold)."""

    inertia: InertiaTensor
    torque: ArrayLike

    def __call__(self, momentum: ArrayLike) -> Array:
        """dL/dt = L × ω + τ with the held τ, N·m."""
        return self.inertia.euler_rhs(momentum, self.torque)

    def evaluate(self, momentum: Sequence[float]) -> tuple[float, float, float]:
        """The same field on Python floats (``GaussLegendre.step_floats``)."""
        return self.inertia.euler_rhs_floats(momentum, self.torque_floats)

    def work_estimate(self, momentum: ArrayLike, period: float) -> Array:
        """Leading-order energy change, J, when τ is held for ``period`` s from state L.

        Zero-order hold: ΔH = τ·∫ω dt = τ·(ω h + ½h² dω/dt + …); the first term vanishes for
        the servo torque (τ·ω(t_k) = 0, eq. tau.servo.L), leaving ½h² τ·σ⁻¹(L × ω + τ).
        Summed over a run it predicts the sampled-data energy drift, first order in h.
        L of shape (3,) or (..., 3), with τ of the same shape or (3,).
        """
        torque = np.asarray(self.torque, dtype=float)
        omega_dot = self.inertia.angular_velocity(self(momentum))
        return 0.5 * period ** 2 * row_dot(torque, omega_dot)[..., 0]

    def work_estimate_floats(self, momentum: Sequence[float], period: float) -> float:
        """:meth:`work_estimate` of one state on Python floats (the plant's per-step path)."""
        t = self.torque_floats
        a, b, c = self.inertia.angular_velocity_floats(self.evaluate(momentum))
        return 0.5 * period ** 2 * (t[0] * a + t[1] * b + t[2] * c)

    @cached_property
    def torque_floats(self) -> tuple[float, float, float]:
        """τ as 3 Python floats (τ of shape (3,) here; numpy types ArrayLike as not iterable)."""
        x, y, z = cast('Iterable[float]', self.torque)
        return float(x), float(y), float(z)

    def jacobian(self, momentum: Array) -> Array:
        """∂(L × ω)/∂L, 1/s (the held τ does not depend on L)."""
        return self.inertia.euler_jacobian(momentum)

    def rows(self, indices: NDArray[np.intp]) -> HeldTorqueField:
        """The field of the bodies ``indices`` of a batch (τ of shape (B, 3))."""
        return HeldTorqueField(self.inertia.rows(indices),
                               np.asarray(self.torque, dtype=float)[indices])

    def body(self, index: int) -> HeldTorqueField:
        """Body ``index``'s field of a batch.

        σ of :meth:`InertiaTensor.principal`, τ of shape (B, 3): what Newton solves for one body
        that the batch step hands over.
        """
        torque = np.asarray(self.torque, dtype=float)
        return HeldTorqueField(self.inertia.body(index),
                               torque[index] if torque.ndim == 2 else torque)


def substeps(period: float, max_step: float) -> tuple[int, float]:
    """Split ``period`` into the fewest equal steps no longer than ``max_step`` (1e-9 slack)."""
    count = max(1, math.ceil(period / max_step - 1e-9))
    return count, period / count


@dataclass
class RigidBodyPlant:
    """State and integrator of the simulated body; time in s, L in N·m·s.

    Args:
        inertia: σ in the body frame.
        momentum: initial body angular momentum L(0).
        max_step: the integration step bound dt, s.
        method: the Gauss–Legendre method (2 stages, order 4, by default).
        quaternion: initial attitude (body → inertial) as a unit quaternion (x, y, z, w);
            :attr:`attitude` is the same as a scipy Rotation.
    """

    inertia: InertiaTensor
    momentum: Array
    max_step: float
    method: GaussLegendre = field(default_factory=GaussLegendre)
    time: float = 0.0
    quaternion: Quaternion = (0.0, 0.0, 0.0, 1.0)
    servo_work: float = 0.0
    work_estimate: float = 0.0

    def __post_init__(self) -> None:
        self.momentum = as_vector3(self.momentum, 'initial_angular_momentum')
        if not self.max_step > 0.0:
            raise ValueError(f'dt must be > 0 s, got {self.max_step}')
        self.initial_energy = float(self.inertia.hamiltonian(self.momentum))
        self._previous: tuple[float, FloatStep] | None = None  # (h, last step): Newton start

    @property
    def attitude(self) -> Rotation:
        """Rotation from the body frame to the inertial frame."""
        return Rotation.from_quat(self.quaternion)

    @attitude.setter
    def attitude(self, rotation: Rotation) -> None:
        self.quaternion = tuple(rotation.as_quat().tolist())

    @property
    def angular_velocity(self) -> Array:
        """ω = σ⁻¹L, rad/s, body frame."""
        return self.inertia.angular_velocity(self.momentum)

    @property
    def energy(self) -> float:
        """H = ½ L·σ⁻¹L, J."""
        return float(self.inertia.hamiltonian(self.momentum))

    def advance(self, torque: ArrayLike, period: float) -> None:
        """Integrate ``period`` s with the body torque τ (N·m) held constant."""
        held = HeldTorqueField(self.inertia, torque)
        self.work_estimate += held.work_estimate_floats(self.momentum.tolist(), period)
        self.integrate(held, period, held.torque_floats)

    def integrate(self, f: VectorField, period: float, torque: ArrayLike | None = None) -> None:
        """Integrate L' = f(L) over ``period`` s, updating attitude and, given τ, the audit."""
        count, h = substeps(period, self.max_step)
        method, omega_of = self.method, self.inertia.angular_velocity_floats
        weights = method.weights.tolist()
        # the float path for a FloatField (one with evaluate); the Protocol is not runtime-checked
        fast = cast('FloatField', f) if hasattr(f, 'evaluate') else None
        tau = None if torque is None else tuple(map(float, cast('Iterable[float]', torque)))
        y, q = tuple(self.momentum.tolist()), self.quaternion
        for _ in range(count):
            if fast is not None:
                previous = self._previous
                start = method.predict(previous[1].stage_derivatives, h) \
                    if previous is not None and previous[0] == h else None
                step = method.step_floats(fast, y, h, start)
                self._previous = h, step
            else:
                step = FloatStep.from_step(method.step(f, np.array(y), h))
            omegas = [omega_of(stage) for stage in step.stages]
            if tau is not None:  # the exact audit: h Σ b_i τ·ω(Y_i)
                t1, t2, t3 = tau
                self.servo_work += h * sum([b * (t1 * w1 + t2 * w2 + t3 * w3)
                                            for b, (w1, w2, w3) in zip(weights, omegas)])  # noqa: B905 - hot
            if method.stages != 2:  # Gauss points off the stages: interpolate (rare path)
                omegas = self.inertia.angular_velocity(gauss2_from_collocation(
                    np.array(y), method.nodes, np.array(step.stages))).tolist()
            q = compose(q, magnus_quaternion(omegas[0], omegas[1], h))
            y = step.y
        self.momentum = np.array(y)
        self.quaternion = q
        self.time += period


@dataclass
class RigidBodyBatch:
    """B simulated bodies advanced together: :class:`RigidBodyPlant` on arrays.

    Args:
        inertia: the batch of diagonal σ (``InertiaTensor.principal``, B bodies).
        momentum: L(0), shape (B, 3), N·m·s, body frames.
        max_step: the integration step bound dt, s (one for the batch).
        attitude: also integrate the attitude quaternions (B, 4), from the identity (the
            magnetorquer needs it; the 2-stage method only).
    """

    inertia: InertiaTensor
    momentum: Array
    max_step: float
    method: GaussLegendre = field(default_factory=GaussLegendre)
    attitude: bool = False

    def __post_init__(self) -> None:
        self.momentum = np.array(self.momentum, dtype=float)
        if self.momentum.shape != (self.inertia.batch, 3):
            raise ValueError(f'initial_angular_momentum needs shape ({self.inertia.batch}, 3), '
                             f'got {self.momentum.shape}')
        if not self.max_step > 0.0:
            raise ValueError(f'dt must be > 0 s, got {self.max_step}')
        if self.attitude and self.method.stages != 2:
            raise ValueError('the batch attitude needs the 2-stage method, got '
                             f'{self.method.stages} stages')
        self.initial_energy = self.energy
        self.quaternion: Array = np.tile([0.0, 0.0, 0.0, 1.0], (len(self.momentum), 1))
        self._previous: tuple[float, tuple[Array, ...]] | None = None

    @property
    def angular_velocity(self) -> Array:
        """ω of each body, rad/s, shape (B, 3)."""
        return self.inertia.angular_velocity(self.momentum)

    @property
    def energy(self) -> Array:
        """H of each body, J, shape (B,)."""
        return np.asarray(self.inertia.hamiltonian(self.momentum))

    def advance(self, torque: Array, period: float) -> None:
        """Integrate ``period`` s with the body torques τ (B, 3), N·m, held constant."""
        held = HeldTorqueField(self.inertia, torque)
        count, h = substeps(period, self.max_step)
        method = self.method
        y, q = self.momentum, self.quaternion
        for _ in range(count):
            previous = self._previous
            start = method.predict_batch(previous[1], h) \
                if previous is not None and previous[0] == h else None
            step = method.step_batch(held, y, h, start)
            self._previous = h, step.stage_derivatives
            if self.attitude:
                omegas = [self.inertia.angular_velocity(stage) for stage in step.stages]
                q = compose_batch(q, magnus_quaternions(omegas[0], omegas[1], h))
            y = step.y
        self.momentum, self.quaternion = y, q
