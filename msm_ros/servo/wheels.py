# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Reaction-wheel allocation of the MSM torque and its feasibility (pure numpy).

:class:`WheelAllocator`: motor torques u (N·m) such that the body's own L = σω obeys
dL/dt = L × ω + s·τ_request (eq. MPdotL with the servo torque of eq. tau.servo.L scaled by
one common factor s ∈ [0, 1]): u = −G⁺(s τ + ω × G h_s) + r u_null, the gyroscopic
coupling cancelled in full, the null-space term (N > 3, Basilisk ``rwNullSpace``) driving
Ω toward ``wheel_speed_bias`` with no body torque. Torque, power and speed limits all bound
s (then r), so the body torque stays parallel to the request and τ·ω = 0.
:func:`wheel_feasibility` predicts the wheel momentum an alignment needs. Derivations:
docs/actuation.md, "Reaction wheels".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.gyrostat import GyrostatField, GyrostatPlant, WheelSet
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.rigid_body import InertiaTensor, as_vector3, cross
from msm_ros.servo.spec import Spec, bounds, numbers
from msm_ros.typing import Array

__all__ = ['WheelAllocation', 'WheelAllocator', 'Feasibility', 'wheel_feasibility',
           'wheel_specs', 'non_negatives', 'simulate_wheel_loop', 'SPEED_MARGIN']

#: The allocator keeps |Ω| below this fraction of Ω_max, so the plant's rule (a torque
#: past Ω_max is refused) never turns the body torque off the request.
SPEED_MARGIN = 0.98
_METHOD = GaussLegendre()
ITERATIONS = 2


def non_negatives(value: list[float]) -> list[float]:
    """A non-empty list of finite numbers ≥ 0."""
    values = numbers(value)
    if any(v < 0.0 for v in values):
        raise ValueError(f'must all be >= 0, got {values}')
    return values


def wheel_specs(whose: str) -> list[Spec]:
    """``wheel_inertia``, ``wheel_speed_limit`` and ``wheel_power_limit`` (N values or one)."""
    return [
        Spec('wheel_inertia', [0.01], whose + 'wheels: spin inertia J_s of each wheel, kg·m² '
             '(N values in joints order, or one for all)', bounds, read_only=True),
        Spec('wheel_speed_limit', [600.0], whose + 'wheels: Ω_max of each wheel, rad/s '
             '(relative to the body)', bounds, read_only=True),
        Spec('wheel_power_limit', [0.0], whose + 'wheels: mechanical power limit |u Ω| of '
             'each wheel, W; 0 = none', non_negatives, read_only=True),
    ]


def _largest_scale(base: Array, direction: Array, low: Array, high: Array
                   ) -> tuple[float, int | None]:
    """The largest s ∈ [0, 1] with low ≤ base + s·direction ≤ high, and the wheel setting it.

    ``base`` lies within the bounds; the wheel is None when s = 1.
    """
    room = np.where(direction > 0.0, high - base, low - base)
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.where(direction != 0.0, room / direction, math.inf)
    index = int(np.argmin(ratio))
    if ratio[index] >= 1.0:
        return 1.0, None
    return max(0.0, float(ratio[index])), index


class WheelAllocation(NamedTuple):
    """One allocated sample.

    Commands u (N·m), the common factor s of the request, the factor r of the null-space
    term, the wheel that limited s (or None) and why nothing or only part was commanded
    (None if all of it was).
    """

    commands: Array
    scale: float
    null_scale: float
    limiting: int | None
    reason: str | None = None

    @property
    def saturated(self) -> bool:
        """Whether a limit scaled the request (s < 1)."""
        return self.scale < 1.0


@dataclass(frozen=True)
class WheelAllocator:
    """Minimum-norm wheel torques: gyroscopic cancellation, null-space bias, one limit factor.

    Args:
        wheels: spin axes G and inertias J_s. torque_limits: u_max (N,), N·m.
        speed_limits: Ω_max (N,), rad/s. power_limits: P_max (N,), W (0 = none).
        period: the control period T, s (the horizon of the speed limit).
        bias: the wheel speeds (N,), rad/s, the null-space term drives Ω toward (N > 3).
        null_gain: its rate, 1/s (0 = off).
        inertia: σ of the body; given, the held body torque is made ⊥ W = ∫ω dt over the
            period, predicted with the gyrostat itself (the energy-conserving hold of
            :mod:`msm_ros.law.sampled_data` applied to the wheels' torque).
    """

    wheels: WheelSet
    torque_limits: Array
    speed_limits: Array
    power_limits: Array
    period: float
    bias: Array
    null_gain: float = 0.1
    inertia: InertiaTensor | None = None

    @cached_property
    def pseudo_inverse(self) -> Array:
        """G⁺ = Gᵀ(GGᵀ)⁻¹ (N × 3; Basilisk ``rwMotorTorque``)."""
        inverse: Array = np.asarray(np.linalg.pinv(self.wheels.axes), dtype=float)
        return inverse

    @cached_property
    def null_projector(self) -> Array:
        """𝟙 − G⁺G, onto the wheel torques that put no torque on the body."""
        projector: Array = np.eye(self.wheels.count) - self.pseudo_inverse @ self.wheels.axes
        return projector

    def bounds(self, speeds: Array) -> tuple[Array, Array]:
        """Per wheel [low, high] on u.

        The torque and power limits, and the speed reached in one period kept within
        SPEED_MARGIN·Ω_max (u = 0 always allowed).
        """
        high: Array = np.array(self.torque_limits, dtype=float)
        power = self.power_limits > 0.0
        speed = np.abs(speeds)
        capped = power & (speed > 0.0)
        high[capped] = np.minimum(high[capped], self.power_limits[capped] / speed[capped])
        reach = self.wheels.inertia / self.period
        limit = SPEED_MARGIN * self.speed_limits
        low = np.maximum(-high, np.minimum(reach * (-limit - speeds), 0.0))
        high = np.minimum(high, np.maximum(reach * (limit - speeds), 0.0))
        return low, high

    def hold_prediction(self, omega: Array, wheel_momenta: Array, commands: Array
                        ) -> tuple[Array, Array]:
        """W = ∫ω dt (rad) and the mean coupling (1/T)∫ω × G h_s dt (N·m) over one period.

        ``commands`` held: one Gauss–Legendre step of the gyrostat, the plant's quadrature.
        """
        assert self.inertia is not None
        field = GyrostatField(self.inertia, self.wheels, commands, np.zeros(self.wheels.count))
        start = np.concatenate([self.inertia.angular_momentum(omega), wheel_momenta])
        guess = self.period * _METHOD.nodes[:, None] * field(start)  # Euler: fewer iterations
        stages = _METHOD.step(field, start, self.period, guess).stages
        rates = self.inertia.angular_velocity(stages[:, :3])
        window: Array = self.period * (_METHOD.weights @ rates)
        coupling: Array = _METHOD.weights @ cross(rates, stages[:, 3:] @ self.wheels.axes.T)
        return window, coupling

    def allocate(self, torque: ArrayLike, omega: ArrayLike, speeds: ArrayLike
                 ) -> WheelAllocation:
        """Wheel torques u for the body torque τ (N·m, body frame).

        At body rate ω (rad/s) and wheel speeds Ω (rad/s); non-finite or malformed inputs give
        zero commands and a reason.
        """
        count = self.wheels.count
        try:
            request = as_vector3(torque, 'torque')
            rate = as_vector3(omega, 'omega')
            spin = np.array(speeds, dtype=float).reshape(-1)
            if spin.shape != (count,) or not np.all(np.isfinite(spin)):
                raise ValueError(f'wheel speeds need {count} finite values, got {spin.tolist()}')
        except ValueError as err:
            return WheelAllocation(np.zeros(count), 0.0, 0.0, None, str(err))
        axes, inverse = self.wheels.axes, self.pseudo_inverse
        wheel_momenta = self.wheels.momenta(rate, spin)
        coupling = cross(rate, axes @ wheel_momenta)
        if self.inertia is not None:  # hold the period's mean coupling, all of it ⊥ W
            held, wanted = request, request
            for _ in range(ITERATIONS):
                window, coupling = self.hold_prediction(rate, wheel_momenta,
                                                        -inverse @ (held + coupling))
                unit = window / max(float(np.linalg.norm(window)), 1e-300)
                coupling = coupling - (coupling @ unit) * unit
                held = wanted - (wanted @ unit) * unit
            request = held
        gyroscopic = -inverse @ coupling
        along = -inverse @ request
        low, high = self.bounds(spin)
        reason = None
        if np.all((gyroscopic >= low) & (gyroscopic <= high)):
            scale, limiting = _largest_scale(gyroscopic, along, low, high)
            base = gyroscopic + scale * along
        else:  # the cancellation alone exceeds the limits: scale it, request nothing
            part, limiting = _largest_scale(np.zeros(count), gyroscopic, low, high)
            scale, base = 0.0, part * gyroscopic
            reason = 'gyroscopic cancellation saturated'
        null = self.null_projector @ (-self.null_gain * self.wheels.inertia
                                      * (spin - self.bias))
        null_scale, _ = _largest_scale(base, null, low, high) if count > 3 else (0.0, None)
        commands = np.clip(base + null_scale * null, low, high)  # round-off only
        if reason is None and limiting is not None:
            reason = f'wheel {limiting} at its limit'
        return WheelAllocation(commands, scale, null_scale, limiting, reason)


class Feasibility(NamedTuple):
    """What an alignment asks of the wheels along the ideal MSM path (SI units).

    ``feasible``: no wheel passes Ω_max; ``peak_speeds`` (N,) the largest |Ωᵢ| and
    ``peak_wheel_momentum`` the largest |G h_s| (N·m·s) on the way; ``final_wheel_momentum``
    |h − L| at the end; ``total_momentum`` |h|; ``target_momentum`` √(2H·I_target);
    ``saturating_wheel`` and ``saturation_time`` (s) the first wheel past Ω_max, or None.
    """

    feasible: bool
    peak_speeds: Array
    peak_wheel_momentum: float
    final_wheel_momentum: float
    total_momentum: float
    target_momentum: float
    saturating_wheel: int | None
    saturation_time: float | None


def wheel_feasibility(law: MetriplecticLaw, momentum: ArrayLike, wheels: WheelSet,
                      speed_limits: ArrayLike, *, wheel_speeds: ArrayLike | None = None,
                      duration: float = 1500.0, samples: int = 3001) -> Feasibility:
    """The wheel speeds the MSM path from L(0) needs (pure).

    Along the ideal closed loop dL/dt = L × ω + τ_servo (eq. MPdotL) the total momentum
    obeys dh/dt = h × ω in the body frame (no external torque), so the wheels hold
    h − L; their minimum-norm momenta G⁺(h − L) give the speeds Ω = h_s/J_s − Gᵀω.
    ``wheel_speeds``: Ω(0) (default at rest). Raises ValueError without a target axis.
    """
    start = as_vector3(momentum, 'momentum')
    inertia = law.inertia
    energy = float(inertia.hamiltonian(start))
    target = law.target_momentum_norm(energy)
    if target is None:
        raise ValueError('the law has no target axis (gain 0)')
    spin0 = np.zeros(wheels.count) if wheel_speeds is None else np.asarray(wheel_speeds, float)
    total = start + wheels.axes @ wheels.momenta(inertia.angular_velocity(start), spin0)
    field = law.field

    def rhs(_t: float, y: Array) -> Array:
        omega = inertia.angular_velocity(y[:3])
        return np.concatenate([field(y[:3]), cross(y[3:], omega)])

    times = np.linspace(0.0, duration, samples)
    path = solve_ivp(rhs, (0.0, duration), np.concatenate([start, total]), t_eval=times,
                     method='DOP853', rtol=1e-10, atol=1e-12).y.T
    stored = path[:, 3:] - path[:, :3]
    speeds = (stored @ np.linalg.pinv(wheels.axes).T) / wheels.inertia \
        - inertia.angular_velocity(path[:, :3]) @ wheels.axes
    over = np.abs(speeds) > np.asarray(speed_limits, dtype=float)
    first = int(np.argmax(over.any(axis=1))) if over.any() else None
    return Feasibility(first is None, np.max(np.abs(speeds), axis=0),
                       float(np.max(np.linalg.norm(stored, axis=1))),
                       float(np.linalg.norm(stored[-1])), float(np.linalg.norm(total)),
                       float(target), None if first is None else int(np.argmax(over[first])),
                       None if first is None else float(times[first]))



def simulate_wheel_loop(law: MetriplecticLaw, plant: GyrostatPlant, allocator: WheelAllocator,
                        duration: float) -> tuple[Array, Array, int]:
    """The sampled closed loop with wheels, without ROS.

    Every period ω and Ω exact, τ = τ_servo(ω) (eq. tau.servo.L) through ``allocator`` into
    ``plant``. Returns the sample times (s), L (N·m·s) at each and the number of saturated
    samples.
    """
    count = int(round(duration / allocator.period))
    momenta = np.empty((count + 1, 3))
    momenta[0] = plant.momentum
    saturated = 0
    for k in range(count):
        omega = plant.angular_velocity
        allocation = allocator.allocate(law.torque(omega), omega, plant.speeds)
        saturated += allocation.saturated
        plant.advance(allocation.commands, allocator.period)
        momenta[k + 1] = plant.momentum
    times: Array = allocator.period * np.arange(count + 1, dtype=float)
    return times, momenta, saturated
