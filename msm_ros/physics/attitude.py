# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Attitude of the body frame in the inertial frame, integrated from body angular velocity.

R maps body-frame vectors to the inertial frame and obeys dR/dt = R [ω]× (ω in the body
frame); each step applies the fourth-order Magnus exponential of ω at the two Gauss points,
on unit quaternions (x, y, z, w; scipy's scalar-last) as floats, since a scipy Rotation costs
more than the whole increment; compiled (:func:`msm_ros.compat.jit`), so the plant kernels
(:mod:`msm_ros.physics.kernels`) call them. The formula: docs/physics.md#the-model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from msm_ros.jit import jit
from msm_ros.typing import Array

__all__ = ['magnus_quaternion', 'magnus_quaternions', 'compose', 'compose_batch',
           'gauss2_weights']

Quaternion = tuple[float, float, float, float]

_GAUSS2_NODES = np.array([0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0])
_COMMUTATOR = math.sqrt(3.0) / 12.0
_SERIES_BELOW = 1e-4  # rad: sin(θ/2)/θ by its series, exact to round-off below this


@jit(inline=True)
def _magnus_vector(omega_1: Sequence[float], omega_2: Sequence[float],
                   h: float) -> tuple[float, float, float]:
    """The Magnus-4 rotation vector θ over h from ω at the two Gauss points."""
    a, b, c = omega_1
    u, v, w = omega_2
    k = _COMMUTATOR * h * h
    x = 0.5 * h * (a + u) + k * (b * w - c * v)
    y = 0.5 * h * (b + v) + k * (c * u - a * w)
    z = 0.5 * h * (c + w) + k * (a * v - b * u)
    return x, y, z


@jit(inline=True)
def magnus_quaternion(omega_1: Sequence[float], omega_2: Sequence[float],
                      h: float) -> Quaternion:
    """exp([θ]×) of the Magnus-4 θ over h s from ω (rad/s, body frame) at the Gauss points."""
    x, y, z = _magnus_vector(omega_1, omega_2, h)
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < _SERIES_BELOW:
        scale = 0.5 - angle * angle / 48.0
    else:
        scale = math.sin(0.5 * angle) / angle
    return scale * x, scale * y, scale * z, math.cos(0.5 * angle)


@jit
def magnus_quaternions(omega_1: Array, omega_2: Array, h: float) -> Array:
    """:func:`magnus_quaternion` of B bodies: ω (B, 3) at the Gauss points → (B, 4)."""
    out = np.empty((omega_1.shape[0], 4))
    for b in range(omega_1.shape[0]):
        out[b, 0], out[b, 1], out[b, 2], out[b, 3] = magnus_quaternion(omega_1[b], omega_2[b], h)
    return out


@jit(inline=True)
def compose(p: Quaternion, q: Quaternion) -> Quaternion:
    """The quaternion of Rotation(p) * Rotation(q) (q applied first), renormalized."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    x = pw * qx + qw * px + py * qz - pz * qy
    y = pw * qy + qw * py + pz * qx - px * qz
    z = pw * qz + qw * pz + px * qy - py * qx
    w = pw * qw - px * qx - py * qy - pz * qz
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return x / norm, y / norm, z / norm, w / norm


@jit
def compose_batch(p: Array, q: Array) -> Array:
    """:func:`compose` of B pairs of quaternions, (B, 4) each."""
    out = np.empty((p.shape[0], 4))
    for b in range(p.shape[0]):
        out[b, 0], out[b, 1], out[b, 2], out[b, 3] = compose(p[b], q[b])
    return out


def gauss2_weights(nodes: Array) -> Array:
    """Weights (2, s + 1) of (y0, Y_1..Y_s) giving the collocation polynomial at the Gauss points.

    The polynomial passes through (0, y0) and (c_i, Y_i); shape (0, s + 1) for the 2-stage
    method, whose stage values already sit there.
    """
    if nodes.shape == (2,) and np.allclose(nodes, _GAUSS2_NODES, rtol=0.0, atol=1e-15):
        return np.empty((0, 3))
    abscissae = np.concatenate(([0.0], nodes))
    return np.array([[np.prod([(x - xk) / (xj - xk) for k, xk in enumerate(abscissae) if k != j])
                      for j, xj in enumerate(abscissae)] for x in _GAUSS2_NODES])
