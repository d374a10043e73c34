# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The scene's geometry against the state: arrows, body shape, target axis, throttle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.view.scene import BODY_SIZE, TORQUE_HORIZON, Scene, Throttle, body_shape

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@pytest.mark.parametrize('values', [[10.0, 5.0, 1.0], [3.0, 2.0, 1.5],
                                    [2.0, 0.1, 0.3, 0.1, 3.0, -0.2, 0.3, -0.2, 2.5]])
def test_arrows_are_l_omega_tau_rotated_by_the_attitude(values):
    inertia = InertiaTensor.from_values(values)
    rng = np.random.default_rng(4)
    scene = Scene(inertia, np.array([1.0, 0.1, 0.1]), inertia.paper_axes[0])
    for _ in range(20):
        quaternion = _unit(rng.normal(size=4))
        momentum, torque = rng.normal(size=3), rng.normal(size=3) * 1e-2
        frame = scene.frame(quaternion, momentum, torque)
        attitude = Rotation.from_quat(quaternion)
        body = [momentum, inertia.angular_velocity(momentum), torque]
        for arrow, vector in zip(frame.arrows, body, strict=True):
            np.testing.assert_allclose(_unit(arrow), attitude.apply(_unit(vector)), atol=1e-12)
        np.testing.assert_allclose(np.abs(frame.quaternion), np.abs(quaternion), atol=1e-12)
        axis = attitude.apply(np.array(inertia.principal_axes[:, inertia.paper_axes[0].index]))
        np.testing.assert_allclose(np.abs(_unit(frame.axis) @ axis), 1.0, atol=1e-12)


def test_arrow_lengths_follow_the_reference_state_scales():
    momentum = np.array([1.0, 0.1, 0.1])
    scene = Scene(PAPER, momentum)
    frame = scene.frame(np.array([0.0, 0.0, 0.0, 1.0]), 2 * momentum, momentum * 1e-3)
    lengths = np.linalg.norm(frame.arrows, axis=1)
    np.testing.assert_allclose(lengths[:2], [2 * BODY_SIZE, 2 * BODY_SIZE], rtol=1e-12)
    np.testing.assert_allclose(lengths[2], 1e-3 * TORQUE_HORIZON * BODY_SIZE, rtol=1e-12)
    assert frame.axis is None


def test_box_has_the_principal_moments_of_a_uniform_box():
    inertia = InertiaTensor.from_values([3.0, 2.0, 1.5])
    shape = body_shape(inertia)
    a, b, c = shape.size ** 2  # I_i ∝ the sum of the other two edges squared
    ratios = np.array([b + c, a + c, a + b]) / inertia.principal_moments
    assert shape.kind == 'box' and shape.size.max() == pytest.approx(BODY_SIZE)
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-12)
    # the principal axes as a proper rotation: each column up to its sign
    np.testing.assert_allclose(np.abs(shape.axes.as_matrix()), np.abs(inertia.principal_axes),
                               atol=1e-12)
    assert np.linalg.det(shape.axes.as_matrix()) == pytest.approx(1.0)


def test_paper_inertia_is_drawn_as_its_flagged_inertia_ellipsoid():
    shape = body_shape(PAPER)
    assert shape.kind == 'ellipsoid' and 'triangle inequality' in shape.note
    np.testing.assert_allclose(shape.size * np.sqrt(PAPER.principal_moments),
                               BODY_SIZE * np.sqrt(PAPER.principal_moments[0]), rtol=1e-12)
    assert 'triangle inequality' in Scene(PAPER, np.ones(3)).label


def test_body_orientation_is_attitude_times_principal_axes():
    inertia = InertiaTensor.from_values([2.0, 0.1, 0.3, 0.1, 3.0, -0.2, 0.3, -0.2, 2.5])
    scene = Scene(inertia, np.ones(3))
    quaternion = _unit(np.array([0.3, -0.2, 0.5, 0.7]))
    frame = scene.frame(quaternion, np.ones(3), np.zeros(3))
    expected = (Rotation.from_quat(quaternion) * scene.shape.axes).as_matrix()
    np.testing.assert_allclose(Rotation.from_quat(frame.shape_quaternion).as_matrix(),
                               expected, atol=1e-12)


def test_throttle_gives_one_scene_per_period_and_obeys_the_wall_cap():
    every = Throttle(0.5, 0.0)
    stamps = range(0, 3_000_000_000, 100_000_000)  # 0.1 s samples for 3 s
    assert [s for s in stamps if every.due(s, now=0.0)] == list(range(0, 3_000_000_000,
                                                                     500_000_000))
    capped = Throttle(0.0, 10.0)  # at most 10 per wall second
    assert [capped.due(k, now=k * 0.03) for k in range(9)] == [True, False, False, False,
                                                              True, False, False, False, True]
