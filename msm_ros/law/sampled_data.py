# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Sampled-data MSM without energy drift: the held torque projected so it does no work.

**The drift.** A digital controller samples ω(t_k) and holds τ_k = τ_servo(ω(t_k))
(eq. tau.servo.L) for the hold interval h. The servo does no work only instantaneously
(τ·ω = 0); over the hold the body turns, and the energy changes by

    ΔH_k = τ_k · W_k,   W_k = ∫_{t_k}^{t_k+h} ω dt = ω_k h + ½h² ω̇_k + O(h³),

i.e. ½h² τ_k·ω̇_k per period (:meth:`msm_ros.law.metriplectic.HeldTorqueField.work_estimate`),
a relative drift O(h) over a fixed time.

**The option.** Predict W_k from the body model — Euler's equations with the held torque
itself (the torque changes ω during the hold, ω̇ = σ⁻¹(L × ω + τ)) — and hold instead

    τ̃_k = τ_k − (τ_k·Ŵ_k) Ŵ_k,   Ŵ_k = W_k(τ̃_k)/|W_k(τ̃_k)|,

so τ̃_k·W_k = 0: the held torque does no work over the interval. W depends on τ̃ only at
O(h²), so the fixed point is found by a few substitutions (:func:`energy_conserving_torque`).
W is computed as the plant computes its work: Gauss–Legendre steps no longer than
``max_step`` and W = Σ h Σ_i b_i ω(Y_i), for which H(t+h) − H(t) = τ·W holds exactly for a
quadratic H. With the controller's steps equal to the plant's, the simulated drift is at
round-off. Against an exact (continuous) body the residual is the quadrature error of W:
O(h·h_s^{2s}) per period, a global relative drift O(h_s^{2s}) (fourth order in the
prediction step h_s for s = 2), instead of first order in h.

**Metriplectic character.** The correction is along Ŵ = ω̂ + O(h), and τ·Ŵ = O(h)|τ|, so
L·τ̃ = L·τ − O(h)·(τ·Ŵ)(L·Ŵ): the Casimir |L|² still moves with the sign of the gain at the
rate of eq. tau.servo.L up to O(h) (checked in the tests), and the equilibria are unchanged
(τ = 0 there, so τ̃ = 0).

**Latency.** If the torque computed from the sample at t_k is applied only from t_k + d
(transport latency d ≤ h), the previous torque τ_{k−1} acts on [t_k, t_k + d] and τ_k on
[t_k + d, t_k + d + h]. Uncompensated this adds τ_k·ω̇ d h per period, O(d) drift even
with the projection. Given ``latency`` and the ``pending`` torque, the prediction first
propagates L over d under τ_{k−1}, then integrates W over the shifted window (split at the
next sample, t_k + h, as a plant stepping at sample times does), so the drift returns to
round-off for a known, constant d.

**Batches.** :func:`propagate`, :func:`hold_integral` and :func:`energy_conserving_torque`
also take B bodies at once: L and τ of shape (B, 3) with σ of
:meth:`~msm_ros.physics.rigid_body.InertiaTensor.principal`; the steps are then
:meth:`~msm_ros.physics.integrators.GaussLegendre.step_batch` (fixed point, row by row
stopping; one body's path is Newton, the same stage equations to round-off) and each body
stops the substitution by its own test, so a body's torque does not depend on the batch.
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
            for weight, stage in zip(weights, batch.stages):  # noqa: B905 - both s long
                integral = integral + (h * weight) * inertia.angular_velocity(stage)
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
        latency, pending: transport latency d (0 ≤ d ≤ h, s) and the torque held before.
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
    """:func:`energy_conserving_torque` of B bodies, (B, 3): each row substitutes until its
    own change is ≤ 1e-12 of its |τ| (a zero torque stays zero)."""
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
