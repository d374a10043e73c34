# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Attitude from body angular velocity: conserves spatial momentum, fourth-order accurate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from msm_ros.physics.attitude import gauss2_weights
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

BODY = InertiaTensor.from_values([10.0, 5.0, 1.0])


def test_free_body_keeps_its_inertial_angular_momentum():
    plant = RigidBodyPlant(BODY, np.array([0.3, 1.0, 0.2]), max_step=0.02)
    spatial0 = plant.attitude.apply(plant.momentum)
    for _ in range(500):
        plant.advance(np.zeros(3), 0.1)
    np.testing.assert_allclose(plant.attitude.apply(plant.momentum), spatial0, atol=1e-9)
    assert np.linalg.norm(plant.attitude.as_rotvec()) > 0.5  # it did rotate


def _reference_attitude(momentum0: np.ndarray, end: float) -> Rotation:
    """R and L together with DOP853: dR/dt = R[ω]×, dL/dt = L × ω (body frame)."""
    def rhs(t, y):
        momentum, matrix = y[:3], y[3:].reshape(3, 3)
        omega = BODY.angular_velocity(momentum)
        skew = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]],
                         [-omega[1], omega[0], 0]])
        return np.concatenate([np.cross(momentum, omega), (matrix @ skew).ravel()])
    y = solve_ivp(rhs, (0.0, end), np.concatenate([momentum0, np.eye(3).ravel()]),
                  method='DOP853', rtol=1e-13, atol=1e-14).y[:, -1]
    return Rotation.from_matrix(y[3:].reshape(3, 3))


def test_attitude_converges_with_fourth_order():
    momentum0 = np.array([0.3, 1.0, 0.2])
    end = 20.0
    reference = _reference_attitude(momentum0, end)
    errors = []
    for step in (0.2, 0.1):
        plant = RigidBodyPlant(BODY, momentum0, max_step=step)
        plant.advance(np.zeros(3), end)
        errors.append(np.linalg.norm((reference.inv() * plant.attitude).as_rotvec()))
    assert errors[1] < 1e-5
    assert np.log2(errors[0] / errors[1]) == pytest.approx(4.0, abs=0.4)


def test_three_stage_method_interpolates_the_gauss_points():
    method = GaussLegendre(3)
    y0 = np.array([1.0, 2.0, 3.0])

    def cubic(t: np.ndarray) -> np.ndarray:
        # stage values on a cubic; the interpolant must reproduce it at the 2-point Gauss nodes
        return y0 + np.outer(t ** 3 - t, [1.0, -2.0, 0.5])

    values = gauss2_weights(method.nodes) @ np.vstack((y0, cubic(method.nodes)))
    gauss = np.array([0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6])
    np.testing.assert_allclose(values, cubic(gauss), atol=1e-14)
