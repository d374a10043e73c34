# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulated plant: a free rigid body under a torque held over each control period.

:class:`RigidBodyPlant` advances L (eq. MPdotL with the servo term replaced by the applied,
held torque) with Gauss–Legendre steps and the attitude with the Magnus increment, and keeps
an exact energy audit (H(t+h) − H(t) = h Σ b_i τ·ω(Y_i), so ``servo_work`` accounts for
every joule). Its steps run in the compiled kernels of :mod:`msm_ros.physics.kernels`;
:class:`RigidBodyBatch` is the same plant for B bodies at once, through the same kernel per
body, so a batch of one has the same bits. See docs/physics.md#the-model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from msm_ros.jit import PARALLEL_LOCK
from msm_ros.physics import kernels
from msm_ros.physics.attitude import Quaternion, gauss2_weights
from msm_ros.physics.integrators import GaussLegendre, VectorField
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

    @cached_property
    def kernel_arrays(self) -> tuple[Array, Array]:
        """(σ⁻¹, τ) as the kernels take them: (3, 3) and (3,), or (B, 3, 3) and (B, 3)."""
        return self.inertia.inverse, np.ascontiguousarray(self.torque, dtype=float)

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

    def jacobian(self, momentum: Array) -> Array:
        """∂(L × ω)/∂L, 1/s (the held τ does not depend on L)."""
        return self.inertia.euler_jacobian(momentum)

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


def _floats(torque: ArrayLike) -> tuple[float, float, float]:
    """τ (3,) of any type as the tuple of Python floats the kernels take."""
    x, y, z = np.asarray(torque, dtype=float).reshape(3).tolist()
    return x, y, z


class _InState:
    """A plant attribute kept in the kernels' state vector (slots ``start:stop``), read as floats.

    A dataclass field with this default: ``__init__`` and assignments write the vector.
    """

    def __init__(self, start: int, stop: int, default: float | Quaternion) -> None:
        self.start, self.stop, self.default = start, stop, default

    def __get__(self, plant: RigidBodyPlant | None, owner: type) -> Any:
        if plant is None:
            return self.default
        values = plant._state[self.start:self.stop].tolist()
        return values[0] if self.stop - self.start == 1 else tuple(values)

    def __set__(self, plant: RigidBodyPlant, value: float | Quaternion) -> None:
        plant.__dict__.setdefault('_state', np.zeros(kernels.STATE_SIZE))[
            self.start:self.stop] = value


class _Momentum:
    """:attr:`RigidBodyPlant.momentum`: L of the state vector, copied when first read after a step.

    A step books L into the state vector alone, so a loop that reads its gyro from the vector
    (the nodes') makes no array per step; an assigned L goes into the vector at the next step.
    """

    def __get__(self, plant: RigidBodyPlant | None, owner: type) -> Array:
        if plant is None:
            raise AttributeError('momentum')  # the class has no L
        fields = plant.__dict__
        value: Array | None = fields.get('_current')
        if value is None and '_momentum' in fields:  # a step since the last read
            value = fields['_current'] = plant._loaded = plant._momentum.copy()
        return value  # type: ignore[return-value]

    def __set__(self, plant: RigidBodyPlant, value: Array) -> None:
        plant.__dict__['_current'] = value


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

    ``quaternion``, ``servo_work`` and ``work_estimate`` live in the kernels' state vector
    (:func:`msm_ros.physics.kernels.advance`), with L.
    """

    inertia: InertiaTensor
    momentum: Array  # read and written through _Momentum (installed below the class)
    max_step: float
    method: GaussLegendre = field(default_factory=GaussLegendre)
    time: float = 0.0
    quaternion: Quaternion = _InState(3, 7, (0.0, 0.0, 0.0, 1.0))  # type: ignore[assignment]
    servo_work: float = _InState(7, 8, 0.0)  # type: ignore[assignment]
    work_estimate: float = _InState(8, 9, 0.0)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.momentum = as_vector3(self.momentum, 'initial_angular_momentum')
        if not self.max_step > 0.0:
            raise ValueError(f'dt must be > 0 s, got {self.max_step}')
        self.initial_energy = float(self.inertia.hamiltonian(self.momentum))
        method = self.method
        # the state vector ends with the last step's stage derivatives (the next first guess)
        fields = self.__dict__['_state']  # q, servo work, estimate as __init__ set them
        self._state: Array = kernels.state_vector(method.stages)
        self._state[:9] = fields[:9]  # the last h stays NaN: no step yet
        first = kernels.STATE_SIZE
        self._derivatives = self._state[first:first + 3 * method.stages].reshape(-1, 3)
        self._model = kernels.pack(self.inertia.inverse, method.tables, method.extrapolation,
                                   gauss2_weights(method.nodes), method.tolerance,
                                   method.max_iterations)
        self._gauss = kernels.gauss_weights(self._model, method.stages)
        self._momentum = self._state[:3]  # a view: copied when read (cheaper than a slice)
        self._loaded: Array | None = None  # the L last written to or read from the vector
        self._schedule: dict[float, tuple[int, float, float]] = {}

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
        return self.inertia.angular_velocity(self._load()[:3])  # no copy of L made

    @property
    def energy(self) -> float:
        """H = ½ L·σ⁻¹L, J."""
        return float(self.inertia.hamiltonian(self._load()[:3]))

    def gyro_floats(self) -> tuple[tuple[float, float, float], Quaternion]:
        """ω = σ⁻¹L (rad/s, body frame) and the quaternion as Python floats: an exact gyro."""
        sample = kernels.gyro(self._model, self._load())
        return sample[:3], sample[3:]

    def advance(self, torque: ArrayLike, period: float) -> None:
        """Integrate ``period`` s with the body torque τ (N·m) held constant."""
        tau = torque if isinstance(torque, tuple) else _floats(torque)
        try:
            count, h, half_square = self._schedule[period]
        except KeyError:  # the substeps and ½ period² of the work estimate, once per period
            count, h, half_square = self._schedule[period] = (
                *substeps(period, self.max_step), 0.5 * period ** 2)
        state = self._load()
        done = kernels.advance(self._model, tau, state, h, count, half_square)
        if done < count:
            self._newton(tau, h, count, done)
        self._current = None  # L is the state vector's now
        self.time += period

    def _newton(self, tau: kernels.Torque, h: float, count: int, done: int) -> None:
        """:meth:`advance` on from step ``done`` of ``count``: that one by Newton, then the kernel.

        The kernel stopped there because the fixed point stopped contracting.
        """
        method, state = self.method, self._state
        while done < count:
            step = method.step(HeldTorqueField(self.inertia, tau), state[:3].copy(), h)
            self._derivatives[:] = step.stage_derivatives
            kernels.book(method.tables, self._gauss, self.inertia.inverse, tau, state, step.y,
                         step.stages, h)
            state[9] = h  # the next step starts from this one's derivatives
            done += 1 + kernels.advance(self._model, tau, state, h, count - done - 1, 0.0)

    def integrate(self, f: VectorField, period: float, torque: ArrayLike | None = None) -> None:
        """Integrate L' = f(L), any field, over ``period`` s by Newton steps.

        Updates the attitude and, given the held τ (N·m), the audit.
        """
        count, h = substeps(period, self.max_step)
        tau = (0.0, 0.0, 0.0) if torque is None else _floats(torque)
        state, method = self._load(), self.method
        for _ in range(count):
            step = method.step(f, state[:3].copy(), h)
            kernels.book(method.tables, self._gauss, self.inertia.inverse, tau, state, step.y,
                         step.stages, h)
        self._store(period)

    def _load(self) -> Array:
        """The kernels' state vector, with L if :attr:`momentum` was assigned since."""
        current = self._current
        if current is not None and current is not self._loaded:
            self._state[:3] = current
            self._loaded = current
        return self._state

    def _store(self, period: float) -> None:
        """L from the kernels' state vector, ``period`` s later."""
        self._current = None
        self.time += period


# after @dataclass, which takes a class attribute for the field's default
RigidBodyPlant.momentum = _Momentum()  # type: ignore[assignment]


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
        self._previous: tuple[float, Array] | None = None

    @property
    def angular_velocity(self) -> Array:
        """ω of each body, rad/s, shape (B, 3)."""
        return self.inertia.angular_velocity(self.momentum)

    @property
    def energy(self) -> Array:
        """H of each body, J, shape (B,)."""
        return np.asarray(self.inertia.hamiltonian(self.momentum))

    def advance(self, torque: Array, period: float,
                moving: NDArray[np.bool_] | None = None) -> None:
        """Integrate ``period`` s with the body torques τ (B, 3), N·m, held constant.

        ``moving`` (B,): only those bodies are integrated; the others keep L, q and their
        last step (a body's step never depends on the other rows: the same bits).
        """
        if moving is None or moving.all():
            self.momentum, self.quaternion, self._previous = self._integrate(
                self.inertia, torque, self.momentum, self.quaternion, self._previous, period)
            return
        rows = np.flatnonzero(moving)
        previous = None if self._previous is None else (self._previous[0],
                                                        self._previous[1][rows])
        y, q, (h, derivatives) = self._integrate(
            self.inertia.rows(rows), np.asarray(torque)[rows], self.momentum[rows],
            self.quaternion[rows], previous, period)
        momentum, quaternion = self.momentum.copy(), self.quaternion.copy()
        momentum[rows], quaternion[rows] = y, q
        memory = (np.zeros((len(momentum), *derivatives.shape[1:])) if self._previous is None
                  else self._previous[1].copy())
        memory[rows] = derivatives
        self.momentum, self.quaternion, self._previous = momentum, quaternion, (h, memory)

    def _integrate(self, inertia: InertiaTensor, torque: Array, y: Array, q: Array,
                   previous: tuple[float, Array] | None,
                   period: float) -> tuple[Array, Array, tuple[float, Array]]:
        """L, q and (h, stage derivatives) of bodies σ ``inertia`` after ``period`` s."""
        held = HeldTorqueField(inertia, torque)
        count, h = substeps(period, self.max_step)
        method = self.method
        for _ in range(count):
            step = method.step_batch(held, y, h, previous[1] if previous is not None
                                     and previous[0] == h else None)
            previous = h, step.stage_derivatives
            if self.attitude:
                q = q.copy()  # a new array each step, as callers keep the old one
                with PARALLEL_LOCK:
                    kernels.attitude_batch(inertia.inverse, q, step.stages, h)
            y = step.y
        assert previous is not None  # count ≥ 1
        return y, q, previous
