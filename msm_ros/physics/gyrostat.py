# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The gyrostat: a rigid body carrying N reaction wheels, integrated energy-exactly.

State y = (L, h_s): the body's own momentum L = σω (N·m·s, body frame; σ without the wheels'
spin inertia) and the wheel momenta h_s,i = J_s,i (ĝᵢ·ω + Ωᵢ). With the net wheel torque
u − f (motor minus friction, N·m) the equations (Schaub & Junkins' form, as Basilisk's
reactionWheelStateEffector) are dL/dt = (L + G h_s) × ω − G (u − f), dh_s/dt = u − f:
eq. MPdotL with the servo torque made by wheels. |h|² (h = L + G h_s) and the kinetic energy
are quadratic in y, so Gauss–Legendre keeps them to round-off and makes the energy audit
exact. Plant-side limits follow Basilisk (:class:`WheelLimits`). Derivation and the
momentum budget: docs/actuation.md, "Reaction wheels".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from msm_ros.errors import ConfigError
from msm_ros.physics.attitude import Quaternion, compose, magnus_quaternion
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import substeps
from msm_ros.physics.rigid_body import InertiaTensor, as_vector3, cross, cross_matrix
from msm_ros.typing import Array

__all__ = ['WheelSet', 'WheelLimits', 'GyrostatField', 'GyrostatPlant']


def _per_wheel(values: ArrayLike, count: int, name: str, *, positive: bool) -> Array:
    """N finite values (or one for all) ≥ 0 (> 0 if ``positive``), or ConfigError naming them."""
    array = np.array(values, dtype=float).ravel()
    if array.size == 1:
        array = np.full(count, float(array[0]))
    if array.shape != (count,) or not np.all(np.isfinite(array)) or np.any(array < 0.0) \
            or (positive and np.any(array == 0.0)):
        rule = '> 0' if positive else '≥ 0'
        raise ConfigError(f'{name} needs {count} finite values {rule} (one per wheel), '
                          f'got {array.tolist()}')
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class WheelSet:
    """N wheels: unit spin axes G (3 × N, body frame) and spin inertias J_s (N,), kg·m²."""

    axes: Array
    inertia: Array

    @classmethod
    def from_values(cls, axes: ArrayLike, inertia: ArrayLike) -> WheelSet:
        """Axes as 3 × N or 3N numbers row major (normalised here), J_s per wheel or one."""
        matrix = np.array(axes, dtype=float)
        if matrix.ndim == 1 and matrix.size % 3 == 0 and matrix.size:
            matrix = matrix.reshape(3, -1)
        if matrix.ndim != 2 or matrix.shape[0] != 3 or not np.all(np.isfinite(matrix)):
            raise ConfigError(f'wheel axes must be 3 × N finite numbers, got {np.shape(axes)}')
        norms = np.linalg.norm(matrix, axis=0)
        if np.any(norms == 0.0):
            raise ConfigError(f'wheel axes {np.flatnonzero(norms == 0.0).tolist()} are zero')
        matrix = matrix / norms
        matrix.setflags(write=False)
        return cls(matrix, _per_wheel(inertia, matrix.shape[1], 'wheel_inertia',
                                      positive=True))

    @property
    def count(self) -> int:
        """The number of wheels N."""
        return int(self.axes.shape[1])

    def speeds(self, omega: Array, momenta: Array) -> Array:
        """Ω = h_s/J_s − Gᵀω, rad/s relative to the body (ω of shape (3,) or (s, 3))."""
        speeds: Array = momenta / self.inertia - omega @ self.axes
        return speeds

    def momenta(self, omega: Array, speeds: Array) -> Array:
        """h_s = J_s (Gᵀω + Ω), N·m·s."""
        momenta: Array = self.inertia * (omega @ self.axes + speeds)
        return momenta


@dataclass(frozen=True)
class WheelLimits:
    """The plant-side rules of Basilisk's reactionWheelStateEffector, per wheel.

    ``torque`` u_max (N·m; clip), ``speed`` Ω_max (rad/s; a torque that would spin a wheel
    past it is refused: zero while |Ω| ≥ Ω_max and uΩ > 0), ``power`` P_max (W, 0 = none;
    |u| ≤ P_max/|Ω|), ``coulomb`` (N·m) and ``viscous`` (N·m·s) friction.
    """

    torque: Array
    speed: Array
    power: Array
    coulomb: Array
    viscous: Array

    @classmethod
    def from_values(cls, count: int, *, torque: ArrayLike, speed: ArrayLike,
                    power: ArrayLike = 0.0, coulomb: ArrayLike = 0.0,
                    viscous: ArrayLike = 0.0) -> WheelLimits:
        """The limits of ``count`` wheels, each given once for all or per wheel."""
        return cls(_per_wheel(torque, count, 'actuator_limits', positive=True),
                   _per_wheel(speed, count, 'wheel_speed_limit', positive=True),
                   _per_wheel(power, count, 'wheel_power_limit', positive=False),
                   _per_wheel(coulomb, count, 'wheel_friction_coulomb', positive=False),
                   _per_wheel(viscous, count, 'wheel_friction_viscous', positive=False))

    def apply(self, command: Array, speeds: Array) -> tuple[Array, Array]:
        """The motor torque a wheel at speed Ω makes of ``command``: (u, limited mask)."""
        u = np.clip(command, -self.torque, self.torque)
        power = np.where(self.power > 0.0, self.power, math.inf)
        bound = np.divide(power, np.abs(speeds), out=np.full_like(u, math.inf),
                          where=speeds != 0.0)
        u = np.clip(u, -bound, bound)
        u = np.where((np.abs(speeds) >= self.speed) & (u * speeds > 0.0), 0.0, u)
        return u, u != command


@dataclass(frozen=True)
class GyrostatField:
    """The gyrostat's dy/dt of y = (L, h_s), the motor torques held.

    ``torque`` (N,) is the motor-minus-Coulomb torque, viscous friction −b Ω is added; y of
    shape (3 + N,) or a stack (s, 3 + N).
    """

    inertia: InertiaTensor
    wheels: WheelSet
    torque: Array
    viscous: Array

    def net_torque(self, y: Array) -> Array:
        """U − f on each wheel, N·m (the held part minus viscous friction b Ω)."""
        if not self.viscous.any():
            return self.torque + 0.0 * y[..., 3:]
        omega = self.inertia.angular_velocity(y[..., :3])
        net: Array = self.torque - self.viscous * self.wheels.speeds(omega, y[..., 3:])
        return net

    def __call__(self, y: Array, /) -> Array:
        """dy/dt at ``y``: body dL/dt and wheel dh_s/dt (docs/actuation.md, Reaction wheels)."""
        momentum, wheel = y[..., :3], y[..., 3:]
        axes = self.wheels.axes
        omega = self.inertia.angular_velocity(momentum)
        net = self.net_torque(y)
        body = cross(momentum + wheel @ axes.T, omega) - net @ axes.T
        return np.concatenate([body, net], axis=-1)

    def jacobian(self, y: Array, /) -> Array:
        """∂(dy/dt)/∂y at ``y``, shape (3 + N, 3 + N), for the Newton iteration."""
        axes, inverse = self.wheels.axes, self.inertia.inverse
        count = self.wheels.count
        omega = self.inertia.angular_velocity(y[:3])
        total = y[:3] + axes @ y[3:]
        spin = cross_matrix(omega)
        jac = np.zeros((3 + count, 3 + count))
        jac[:3, :3] = cross_matrix(total) @ inverse - spin
        jac[:3, 3:] = -spin @ axes
        if self.viscous.any():
            # ∂u_net/∂(L, h_s) = (b Gᵀσ⁻¹, −b/J_s): viscous friction on Ω = h_s/J_s − Gᵀσ⁻¹L
            net = np.hstack([self.viscous[:, None] * (axes.T @ inverse),
                             -np.diag(self.viscous / self.wheels.inertia)])
            jac[:3] -= axes @ net
            jac[3:] = net
        return jac


@dataclass
class GyrostatPlant:
    """State, limits and energy audit of the body with its wheels; time s, SI units.

    Args:
        inertia: σ of the body without the wheels' spin inertia, body frame.
        wheels: spin axes and inertias. limits: the plant-side rules (:class:`WheelLimits`).
        momentum: L(0) = σω(0). wheel_speeds: Ω(0), rad/s relative to the body.
        max_step: the integration step bound, s.

    Audit (exact to round-off with Gauss–Legendre): ``motor_work`` = ∫u·Ω dt,
    ``friction_work`` = −∫f·Ω dt, so ΔH + ΔE_wheels = motor_work + friction_work;
    ``servo_work`` = ΔH = −∫ω·G(u − f) dt, the work the wheels did on the body;
    ``motor_energy`` = ∫Σ|uᵢΩᵢ| dt (a battery without regeneration).
    """

    inertia: InertiaTensor
    wheels: WheelSet
    limits: WheelLimits
    momentum: Array
    wheel_speeds: ArrayLike
    max_step: float
    method: GaussLegendre = field(default_factory=GaussLegendre)
    time: float = 0.0
    quaternion: Quaternion = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        self.momentum = as_vector3(self.momentum, 'initial_angular_momentum')
        if not self.max_step > 0.0:
            raise ValueError(f'dt must be > 0 s, got {self.max_step}')
        speeds = np.array(self.wheel_speeds, dtype=float).ravel()
        if speeds.shape != (self.wheels.count,) or not np.all(np.isfinite(speeds)):
            raise ConfigError(f'initial_wheel_speeds needs {self.wheels.count} finite values, '
                              f'got {speeds.tolist()}')
        self.wheel_momentum = self.wheels.momenta(self.angular_velocity, speeds)
        self.angles = np.zeros(self.wheels.count)
        self.applied = np.zeros(self.wheels.count)
        self.limited = 0  # substeps × wheels in which a plant rule changed the command
        self.motor_work = self.friction_work = self.servo_work = self.motor_energy = 0.0
        self.work_estimate = 0.0  # the rigid plant's sampling estimate; none here
        self.initial_energy = self.energy
        self.initial_inertial_momentum = self.inertial_momentum
        self.peak_speeds = np.abs(self.speeds)
        self._previous: tuple[float, Array] | None = None

    @property
    def state(self) -> Array:
        """The state y = (L, h_s), N·m·s."""
        return np.concatenate([self.momentum, self.wheel_momentum])

    @property
    def angular_velocity(self) -> Array:
        """ω = σ⁻¹L, rad/s, body frame."""
        return self.inertia.angular_velocity(self.momentum)

    def gyro_floats(self) -> tuple[tuple[float, float, float], Quaternion]:
        """ω = σ⁻¹L (rad/s, body frame) and the quaternion as Python floats: an exact gyro."""
        return self.inertia.angular_velocity_floats(self.momentum.tolist()), self.quaternion

    @property
    def attitude(self) -> Rotation:
        """Rotation from the body frame to the inertial frame."""
        return Rotation.from_quat(self.quaternion)

    @property
    def speeds(self) -> Array:
        """Ω, rad/s relative to the body."""
        return self.wheels.speeds(self.angular_velocity, self.wheel_momentum)

    @property
    def energy(self) -> float:
        """The body's H = ½L·σ⁻¹L, J (the MSM's conserved quantity)."""
        return float(self.inertia.hamiltonian(self.momentum))

    @property
    def wheel_energy(self) -> float:
        """½ Σ h_s,i²/J_s,i, J: the wheels' kinetic energy (with the body's rate in it)."""
        return float(0.5 * np.sum(self.wheel_momentum ** 2 / self.wheels.inertia))

    @property
    def total_momentum(self) -> Array:
        """H = L + G h_s, N·m·s, body frame."""
        total: Array = self.momentum + self.wheels.axes @ self.wheel_momentum
        return total

    @property
    def inertial_momentum(self) -> Array:
        """H in the inertial frame, N·m·s (conserved with no external torque)."""
        inertial: Array = self.attitude.apply(self.total_momentum)
        return inertial

    def advance(self, command: Sequence[float] | Array, period: float) -> None:
        """Integrate ``period`` s with the motor torque command u (N, N·m) held.

        The plant rules and the Coulomb sign are taken at the start of each step.
        """
        count, h = substeps(period, self.max_step)
        method, command = self.method, np.asarray(command, dtype=float)
        weights = method.weights
        y, q = self.state, self.quaternion
        speeds = self.speeds
        for _ in range(count):
            applied, limited = self.limits.apply(command, speeds)
            self.limited += int(np.count_nonzero(limited))
            coulomb = self.limits.coulomb * np.sign(speeds)
            f = GyrostatField(self.inertia, self.wheels, applied - coulomb, self.limits.viscous)
            previous = self._previous
            start = h * (method.extrapolation @ previous[1]) \
                if previous is not None and previous[0] == h else None
            step = method.step(f, y, h, start)
            self._previous = h, step.stage_derivatives
            self._audit(f, step.stages, applied, h * weights)
            omegas = self.inertia.angular_velocity(step.stages[:, :3])
            if method.stages == 2:
                q = compose(q, magnus_quaternion(omegas[0], omegas[1], h))
            y = step.y
            speeds = self.wheels.speeds(self.inertia.angular_velocity(y[:3]), y[3:])
            np.maximum(self.peak_speeds, np.abs(speeds), out=self.peak_speeds)
        self.momentum, self.wheel_momentum = y[:3].copy(), y[3:].copy()
        self.applied = applied
        self.quaternion = q
        self.time += period

    def _audit(self, f: GyrostatField, stages: Array, applied: Array, weights: Array) -> None:
        """Gauss quadrature of the powers at the stages: exact for the quadratic energies."""
        omegas = self.inertia.angular_velocity(stages[:, :3])
        speeds = self.wheels.speeds(omegas, stages[:, 3:])
        net = f.net_torque(stages)
        self.motor_work += float(weights @ (speeds @ applied))
        self.friction_work += float(weights @ np.sum((net - applied) * speeds, axis=1))
        self.servo_work -= float(weights @ np.sum((omegas @ self.wheels.axes) * net, axis=1))
        self.motor_energy += float(weights @ np.abs(speeds * applied).sum(axis=1))
        self.angles += weights @ speeds
