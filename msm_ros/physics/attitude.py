# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Attitude of the body frame in the inertial frame, integrated from body angular velocity.

R maps body-frame vectors to the inertial frame and obeys dR/dt = R [ω]× (ω in the body
frame); each step applies the fourth-order Magnus exponential of ω at the two Gauss points,
on unit quaternions (x, y, z, w; scipy's scalar-last) as Python floats, since a scipy
Rotation costs more than the whole increment. The formula: docs/physics.md#the-model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from msm_ros.typing import Array

__all__ = ['magnus_quaternion', 'magnus_quaternions', 'compose', 'compose_batch',
           'gauss2_from_collocation']

Quaternion = tuple[float, float, float, float]

_GAUSS2_NODES = np.array([0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0])
_COMMUTATOR = math.sqrt(3.0) / 12.0
_SERIES_BELOW = 1e-4  # rad: sin(θ/2)/θ by its series, exact to round-off below this


def _magnus_vector(omega_1: Sequence[Any], omega_2: Sequence[Any],
                   h: Any) -> tuple[Any, Any, Any]:
    """The Magnus-4 rotation vector θ over h from ω at the two Gauss points.

    Operators only, so it runs on Python floats (the plant) and on arrays of B bodies alike.
    """
    a, b, c = omega_1
    u, v, w = omega_2
    k = _COMMUTATOR * h * h
    x = 0.5 * h * (a + u) + k * (b * w - c * v)
    y = 0.5 * h * (b + v) + k * (c * u - a * w)
    z = 0.5 * h * (c + w) + k * (a * v - b * u)
    return x, y, z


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


def magnus_quaternions(omega_1: Array, omega_2: Array, h: float | Array) -> Array:
    """:func:`magnus_quaternion` of B bodies: ω (B, 3) at the Gauss points → (B, 4)."""
    x, y, z = _magnus_vector(omega_1.T, omega_2.T, h)
    angle = np.sqrt(x * x + y * y + z * z)
    with np.errstate(divide='ignore', invalid='ignore'):
        scale = np.where(angle < _SERIES_BELOW, 0.5 - angle * angle / 48.0,
                         np.sin(0.5 * angle) / angle)
    return np.stack([scale * x, scale * y, scale * z, np.cos(0.5 * angle)], axis=-1)


def _product(p: Sequence[Any], q: Sequence[Any]) -> tuple[Any, Any, Any, Any]:
    """The Hamilton product p q on components (x, y, z, w): floats or arrays."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    x = pw * qx + qw * px + py * qz - pz * qy
    y = pw * qy + qw * py + pz * qx - px * qz
    z = pw * qz + qw * pz + px * qy - py * qx
    w = pw * qw - px * qx - py * qy - pz * qz
    return x, y, z, w


def compose(p: Quaternion, q: Quaternion) -> Quaternion:
    """The quaternion of Rotation(p) * Rotation(q) (q applied first), renormalized."""
    x, y, z, w = _product(p, q)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return x / norm, y / norm, z / norm, w / norm


def compose_batch(p: Array, q: Array) -> Array:
    """:func:`compose` of B pairs of quaternions, (B, 4) each."""
    x, y, z, w = _product(p.T, q.T)
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    return np.stack([x / norm, y / norm, z / norm, w / norm], axis=-1)


def gauss2_from_collocation(y0: Array, nodes: Array, stages: Array) -> Array:
    """Values at the two Gauss points of the collocation polynomial through (0, y0), (c_i, Y_i).

    For the 2-stage method the stage values already sit there and are returned unchanged;
    other stage counts interpolate (the polynomial has degree s, enough for fourth order).
    """
    if nodes.shape == (2,) and np.allclose(nodes, _GAUSS2_NODES, rtol=0.0, atol=1e-15):
        return stages
    abscissae = np.concatenate(([0.0], nodes))
    values = np.vstack((y0, stages))
    basis = np.array([[np.prod([(x - xk) / (xj - xk) for k, xk in enumerate(abscissae) if k != j])
                       for j, xj in enumerate(abscissae)] for x in _GAUSS2_NODES])
    return basis @ values
