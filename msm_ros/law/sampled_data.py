# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Sampled-data MSM without energy drift: the held torque projected so it does no work.

A torque τ_k = τ_servo(ω(t_k)) (eq. tau.servo.L) held for h does work τ_k·W_k, with
W_k = ∫ω dt over the hold (first order in h). :func:`energy_conserving_torque` predicts W_k
with the body model and the held torque itself (Gauss–Legendre, the plant's own
quadrature) and holds τ̃ = τ − (τ·Ŵ)Ŵ, a fixed point found by substitution; an optional
transport latency is propagated first. L and τ may be one body (3,) or B bodies (B, 3).
Derivation, orders and measurements: docs/physics.md §2.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import HeldTorqueField, RigidBodyPlant, substeps
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

__all__ = ['propagate', 'hold_integral', 'energy_conserving_torque', 'simulate_hold']


_DEFAULT_METHOD = GaussLegendre()


def propagate(momentum: Array, torque: Array, inertia: InertiaTensor, duration: float,
              max_step: float, *, method: GaussLegendre = _DEFAULT_METHOD
              ) -> tuple[Array, Array]:
    """L after ``duration`` s under the held τ, and ∫ω dt over it (Gauss quadrature)."""
    integral = np.zeros(np.shape(momentum))
    if duration <= 0.0:
        return momentum, integral
    field = HeldTorqueField(inertia, torque)
    count, h = substeps(duration, max_step)
    if np.ndim(momentum) == 2:  # B bodies: the batch step, Gauss quadrature per row
        weights = method.weights.tolist()
        for _ in range(count):
            batch = method.step_batch(field, momentum, h)
            for i, weight in enumerate(weights):
                integral = integral + (h * weight) * inertia.angular_velocity(batch.stages[:, i])
            momentum = batch.y
        return momentum, integral
    for _ in range(count):
        step = method.step(field, momentum, h)
        integral += h * (method.weights @ inertia.angular_velocity(step.stages))
        momentum = step.y
    return momentum, integral


def hold_integral(momentum: ArrayLike, torque: ArrayLike, inertia: InertiaTensor,
                  period: float, max_step: float, *, latency: float = 0.0,
                  pending: ArrayLike = (0.0, 0.0, 0.0),
                  method: GaussLegendre = _DEFAULT_METHOD) -> Array:
    """W = ∫ω dt (rad) over the window in which ``torque`` is held, from the sample L.

    The window is [d, d + h] after the sample (d = ``latency``), the ``pending`` torque
    acting over [0, d].
    """
    if not 0.0 <= latency <= period:
        raise ValueError(f'latency must be in [0, hold period {period}] s, got {latency}')
    torque = np.asarray(torque, dtype=float)
    start, _ = propagate(np.asarray(momentum, dtype=float), np.asarray(pending, dtype=float),
                         inertia, latency, max_step, method=method)
    middle, first = propagate(start, torque, inertia, period - latency, max_step, method=method)
    _, second = propagate(middle, torque, inertia, latency, max_step, method=method)
    return first + second


def energy_conserving_torque(momentum: ArrayLike, torque: ArrayLike, inertia: InertiaTensor,
                             period: float, max_step: float | None = None, *,
                             latency: float = 0.0, pending: ArrayLike = (0.0, 0.0, 0.0),
                             method: GaussLegendre = _DEFAULT_METHOD,
                             max_iterations: int = 20) -> Array:
    """τ̃ ⟂ W(τ̃): the torque to hold for ``period`` s so that it does no work, N·m.

    Args:
        momentum: L at the sample, N·m·s (body frame).
        torque: the servo torque τ_servo(ω) of eq. tau.servo.L at the sample, N·m.
        period: the hold interval h, s.
        max_step: the prediction step h_s (default h); equal to the plant's dt for an
            exact match with :class:`msm_ros.physics.plant.RigidBodyPlant`.
        inertia: σ of the body model (one body, or B of :meth:`InertiaTensor.principal`).
        latency: transport latency d, 0 ≤ d ≤ h, s.
        pending: the torque held before, over the latency, N·m.
        method: the Gauss–Legendre method of the prediction.
        max_iterations: bound on the fixed-point substitutions.
    """
    torque = np.asarray(torque, dtype=float)
    max_step = period if max_step is None else max_step
    if torque.ndim == 2:
        return _energy_conserving_torques(np.asarray(momentum, dtype=float), torque, inertia,
                                          period, max_step, latency=latency, pending=pending,
                                          method=method, max_iterations=max_iterations)
    scale = np.max(np.abs(torque))
    if scale == 0.0:
        return torque
    held = torque
    for _ in range(max_iterations):
        window = hold_integral(momentum, held, inertia, period, max_step, latency=latency,
                               pending=pending, method=method)
        unit = window / np.linalg.norm(window)
        updated = torque - (torque @ unit) * unit
        converged = np.max(np.abs(updated - held)) <= 1e-12 * scale
        held = updated
        if converged:
            break
    return held


def _energy_conserving_torques(momentum: Array, torque: Array, inertia: InertiaTensor,
                               period: float, max_step: float, *, latency: float,
                               pending: ArrayLike, method: GaussLegendre,
                               max_iterations: int) -> Array:
    """:func:`energy_conserving_torque` of B bodies, (B, 3).

    Each row substitutes until its own change is ≤ 1e-12 of its |τ| (a zero torque stays zero).
    """
    scale = np.max(np.abs(torque), axis=1)
    active = scale > 0.0
    held = torque.copy()
    for _ in range(max_iterations):
        if not active.any():
            break
        window = hold_integral(momentum, held, inertia, period, max_step, latency=latency,
                               pending=pending, method=method)
        norm = np.sqrt(np.einsum('bi,bi->b', window, window))
        with np.errstate(divide='ignore', invalid='ignore'):
            unit = window / norm[:, None]
        updated = torque - np.einsum('bi,bi->b', torque, unit)[:, None] * unit
        converged = np.max(np.abs(updated - held), axis=1) <= 1e-12 * scale
        held[active] = updated[active]
        active &= ~converged
    result: Array = held
    return result


def simulate_hold(initial: ArrayLike, law: MetriplecticLaw, duration: float, period: float,
                  dt: float, *, energy_conserving: bool = False,
                  hold_step: float | None = None, latency: float = 0.0,
                  compensate_latency: bool = True) -> tuple[RigidBodyPlant, Array]:
    """Offline sampled-data loop, the lockstep graph without DDS: sample, τ, hold.

    The torque computed at t_k is applied from t_k + ``latency``; with the option on, the
    prediction knows the latency if ``compensate_latency``; the last torque finishes its
    window. Returns the plant and |L| at each sample (N·m·s).
    """
    inertia = law.inertia
    plant = RigidBodyPlant(inertia, np.asarray(initial, dtype=float), dt)
    hold_step = dt if hold_step is None else hold_step
    pending = np.zeros(3)
    norms = [float(np.linalg.norm(plant.momentum))]
    for _ in range(int(round(duration / period))):
        torque = law.torque(plant.angular_velocity)
        if energy_conserving:
            known = latency if compensate_latency else 0.0
            torque = energy_conserving_torque(plant.momentum, torque, inertia, period,
                                              hold_step, latency=known, pending=pending)
        if latency > 0.0:
            plant.advance(pending, latency)
        plant.advance(torque, period - latency)
        pending = torque
        norms.append(float(np.linalg.norm(plant.momentum)))
    if latency > 0.0:  # let the last torque finish its hold window
        plant.advance(pending, latency)
    return plant, np.array(norms)
