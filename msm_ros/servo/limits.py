# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Actuator limits (controller) and an actuator model (simulator); torques in N·m, body frame.

The MSM torque is ⊥ ω (eq. tau.servo.L): :func:`limit_norm` scales the whole vector, which
keeps that, where clipping components would not; :func:`limit_slew` blends in the previous
torque, so while active τ·ω = 0 holds only approximately. :class:`ActuatorModel` is the
simulator's actuator: norm saturation, a first-order lag and viscous friction τ_f = −c ω,
which does work −c|ω|² and breaks H conservation (docs/physics.md §5).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from msm_ros.typing import Array

__all__ = ['limit_norm', 'limit_norms', 'limit_slew']



def _norm(vector: Array) -> float:
    """|v| of one 3-vector, summed left to right (not BLAS's dot: the same bits on every CPU)."""
    x, y, z = vector.tolist()
    return math.sqrt(x * x + y * y + z * z)


def limit_norm(torque: Array, limit: float) -> tuple[Array, bool]:
    """Scale τ so that |τ| ≤ ``limit`` (N·m; 0 or inf = no limit); returns (τ, saturated).

    One τ (3,) and one limit here; :func:`limit_norms` is the same on a batch.
    """
    if not 0.0 < limit < math.inf:
        return torque, False
    norm = _norm(torque)
    if norm <= limit:
        return torque, False
    return torque * (limit / norm), True


def limit_norms(torque: Array, limit: float | Array) -> tuple[Array, NDArray[np.bool_]]:
    """:func:`limit_norm` of B torques (B, 3) with one limit or one per body (B,), N·m.

    Returns (τ, saturated (B,)). A row within its limit is returned unchanged.
    """
    limit = np.broadcast_to(np.asarray(limit, dtype=float), torque.shape[:1])
    x, y, z = torque[:, 0], torque[:, 1], torque[:, 2]
    norm = np.sqrt(x * x + y * y + z * z)  # limit_norm's order
    saturated = (limit > 0.0) & (limit < math.inf) & (norm > limit)
    with np.errstate(divide='ignore', invalid='ignore'):
        factor = np.where(saturated, limit / norm, 1.0)
    limited: Array = np.where(saturated[:, None], torque * factor[:, None], torque)
    return limited, saturated


def limit_slew(torque: Array, previous: Array | None, max_rate: float,
               dt: float) -> Array:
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
    step = _norm(change)
    allowed = max_rate * dt
    return torque if step <= allowed else previous + change * (allowed / step)
