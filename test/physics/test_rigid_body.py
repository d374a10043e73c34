# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The inertia tensor σ: validation with clear errors, principal axes, H and Euler's equations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.errors import InertiaError
from msm_ros.physics.rigid_body import InertiaTensor, cross


@pytest.mark.parametrize('values, match', [
    ([10.0, -5.0, 1.0], 'positive definite'),
    ([10.0, 0.0, 1.0], 'positive definite'),
    ([10.0, float('nan'), 1.0], 'finite'),
    ([1.0, 2.0], '3 principal moments or 9'),
    ([1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 'symmetric'),
    ([1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0], 'positive definite'),  # eigenvalue -1
])
def test_invalid_inertia_raises_a_clear_error(values, match):
    with pytest.raises(InertiaError, match=match):
        InertiaTensor.from_values(values)


def test_full_tensor_has_the_principal_axes_it_was_built_from():
    rotation = Rotation.from_euler('xyz', [0.3, -0.7, 1.1])
    matrix = rotation.as_matrix() @ np.diag([1.0, 5.0, 10.0]) @ rotation.as_matrix().T
    inertia = InertiaTensor.from_values(matrix.ravel())
    np.testing.assert_allclose(inertia.principal_moments, [1.0, 5.0, 10.0], rtol=1e-12)
    for k in range(3):
        cosine = abs(inertia.principal_axes[:, k] @ rotation.as_matrix()[:, k])
        assert cosine == pytest.approx(1.0, abs=1e-12)


def test_hamiltonian_is_half_l_dot_omega():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    momentum = np.array([1.0, 0.1, 0.1])
    assert inertia.hamiltonian(momentum) == pytest.approx(0.5 * (0.1 + 0.002 + 0.01), rel=1e-15)
    np.testing.assert_allclose(inertia.angular_velocity(momentum), [0.1, 0.02, 0.1])


def test_free_euler_equations_keep_h_and_casimir_stationary():
    rng = np.random.default_rng(1)
    inertia = InertiaTensor.from_values([3.0, 2.0, 1.0])
    momentum = rng.normal(size=(50, 3))
    rate = inertia.euler_rhs(momentum)
    np.testing.assert_allclose(np.sum(rate * momentum, axis=1), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.sum(rate * inertia.angular_velocity(momentum), axis=1), 0.0,
                               atol=1e-14)


def test_cross_matches_numpy():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 7, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), rtol=1e-15, atol=1e-15)


def test_euler_jacobian_matches_finite_differences():
    inertia = InertiaTensor.from_values([4.0, 2.5, 1.0])
    momentum = np.array([0.3, -0.8, 0.5])
    eps = 1e-6
    numeric = np.column_stack([
        (inertia.euler_rhs(momentum + eps * e) - inertia.euler_rhs(momentum - eps * e)) / (2 * eps)
        for e in np.eye(3)])
    np.testing.assert_allclose(inertia.euler_jacobian(momentum), numeric, atol=1e-9)
