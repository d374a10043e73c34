"""Attitude of the body frame in the inertial frame, integrated from body angular velocity.

R maps body-frame vectors to the inertial frame and obeys dR/dt = R [ω]× with ω in the
body frame. Over a step the increment is the fourth-order Magnus exponential built from ω
at the two Gauss points t + (½ ∓ √3/6)h:
    θ = h/2 (ω₁ + ω₂) + (√3/12) h² (ω₁ × ω₂),   R ← R · exp([θ]×),
composed with scipy's :class:`~scipy.spatial.transform.Rotation`, so the quaternion stays
unit by construction.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ['magnus_increment', 'gauss2_from_collocation']

Array = NDArray[np.float64]

_GAUSS2_NODES = np.array([0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0])


def magnus_increment(omega_1: Array, omega_2: Array, h: float) -> Rotation:
    """Rotation over one step of h s from ω (rad/s, body frame) at the two Gauss points."""
    theta = 0.5 * h * (omega_1 + omega_2) + (np.sqrt(3.0) / 12.0) * h * h * np.cross(
        omega_1, omega_2)
    return Rotation.from_rotvec(theta)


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
