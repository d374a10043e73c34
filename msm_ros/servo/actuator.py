# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Actuator limits (controller) and an actuator model (simulator); torques in N·m, body frame.

The MSM torque is perpendicular to ω (eq. tau.servo.L: τ·ω = 0, the servo does no work).
A torque limit must keep that: :func:`limit_norm` scales the whole vector, which keeps its
direction; clipping components would turn it and make the servo do work. A slew-rate
limit (:func:`limit_slew`) blends in the previous torque, which was perpendicular to the
previous ω, so while it is active τ·ω = 0 holds only approximately.

:class:`ActuatorModel` is the plant-side actuator of the simulator: norm saturation, a
first-order lag and viscous friction τ_f = −c ω. Friction is outside the metriplectic
picture (the paper: "provided friction is minimized, so that the present metriplectic
dynamics holds"): it does work dH/dt = −c|ω|² (:func:`friction_power`), so H is no longer
conserved; once aligned with the major axis I₃, H decays as exp(−2ct/I₃)
(:func:`friction_energy_decay_time`) while the servo, whose Casimir rate vanishes there,
cannot restore it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from msm_ros.physics.rigid_body import InertiaTensor

__all__ = ['limit_norm', 'limit_norms', 'limit_slew', 'ActuatorModel', 'friction_power',
           'friction_energy_decay_time']

Vector = NDArray[np.float64]


def limit_norm(torque: Vector, limit: float) -> tuple[Vector, bool]:
    """Scale τ so that |τ| ≤ ``limit`` (N·m; 0 or inf = no limit); returns (τ, saturated).

    One τ (3,) and one limit here; :func:`limit_norms` is the same on a batch.
    """
    if not 0.0 < limit < math.inf:
        return torque, False
    norm = math.sqrt(float(torque @ torque))
    if norm <= limit:
        return torque, False
    return torque * (limit / norm), True


def limit_norms(torque: Vector, limit: float | Vector) -> tuple[Vector, NDArray[np.bool_]]:
    """:func:`limit_norm` of B torques (B, 3) with one limit or one per body (B,), N·m;
    returns (τ, saturated (B,)). A row within its limit is returned unchanged."""
    limit = np.broadcast_to(np.asarray(limit, dtype=float), torque.shape[:1])
    norm = np.sqrt((torque[:, None, :] @ torque[:, :, None])[:, 0, 0])  # τ @ τ's bits
    saturated = (limit > 0.0) & (limit < math.inf) & (norm > limit)
    with np.errstate(divide='ignore', invalid='ignore'):
        factor = np.where(saturated, limit / norm, 1.0)
    limited: Vector = np.where(saturated[:, None], torque * factor[:, None], torque)
    return limited, saturated


def limit_slew(torque: Vector, previous: Vector | None, max_rate: float,
               dt: float) -> Vector:
    """Limit |τ − τ_prev| to ``max_rate``·dt (N·m/s; 0 or inf = off) by scaling the change.

    ``previous`` None is an actuator at rest (zero torque); with no elapsed time (dt ≤ 0,
    e.g. the first sample of a stream) the previous torque is held.
    """
    if not 0.0 < max_rate < math.inf:
        return torque
    previous = np.zeros(3) if previous is None else previous
    if dt <= 0.0:
        return previous
    change = torque - previous
    step = math.sqrt(float(change @ change))
    allowed = max_rate * dt
    return torque if step <= allowed else previous + change * (allowed / step)


def friction_power(omega: Vector, friction: float) -> float:
    """Power of viscous friction τ_f = −c ω: dH/dt = τ_f·ω = −c|ω|², W."""
    return -friction * float(omega @ omega)


def friction_energy_decay_time(inertia: InertiaTensor, friction: float, axis: int = 2) -> float:
    """e-folding time I/(2c), s, of H under friction while spinning about ``axis``."""
    return float(inertia.principal_moments[axis]) / (2.0 * friction) if friction else math.inf


@dataclass(kw_only=True)
class ActuatorModel:
    """Commanded → applied torque of a real actuator, per control period.

    Args:
        torque_limit: saturation of |τ|, N·m (0 = none), applied by norm.
        time_constant: first-order lag T, s (0 = none); over a held period h the
            applied torque moves by (1 − e^(−h/T)) toward the command.
        friction: viscous friction coefficient c, N·m·s (0 = none), τ_f = −c ω.
    """

    torque_limit: float = 0.0
    time_constant: float = 0.0
    friction: float = 0.0
    applied: Vector = field(default_factory=lambda: np.zeros(3))

    @property
    def ideal(self) -> bool:
        return not (self.torque_limit or self.time_constant or self.friction)

    def apply(self, command: Vector, omega: Vector, period: float) -> Vector:
        """The torque held over the next ``period`` s for ``command`` at body rate ω."""
        command, _ = limit_norm(command, self.torque_limit)
        if self.time_constant:
            keep = math.exp(-period / self.time_constant)
            self.applied = command + (self.applied - command) * keep
        else:
            self.applied = command
        return self.applied - self.friction * omega if self.friction else self.applied
