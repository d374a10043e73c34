"""The metriplectic torque (eq. tau.servo.L): no power, Casimir moved with the gain's sign."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msm_ros.physics.metriplectic import (MetriplecticField, casimir_rate, metriplectic_torque,
                                  metriplectic_torque_floats, metriplectic_torque_jacobian,
                                  target_axis)
from msm_ros.physics.rigid_body import InertiaTensor

moments = st.lists(st.floats(0.05, 50.0), min_size=3, max_size=3)
vectors = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-3)
gains = st.floats(-2.0, 2.0).filter(lambda g: abs(g) > 1e-6)
angles = st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3)


def _body(principal, euler) -> InertiaTensor:
    from scipy.spatial.transform import Rotation
    rot = Rotation.from_euler('xyz', euler).as_matrix()
    return InertiaTensor.from_values((rot @ np.diag(principal) @ rot.T).ravel())


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_servo_torque_does_no_work(principal, euler, omega, gain):
    inertia = _body(principal, euler)
    omega = np.array(omega)
    torque = metriplectic_torque(omega, inertia, gain)
    # relative to the size of the terms that cancel: |gain| ω² |L| |ω|
    scale = abs(gain) * (omega @ omega) * np.linalg.norm(inertia.angular_momentum(omega))
    assert abs(torque @ omega) <= 1e-12 * scale * np.linalg.norm(omega)


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_float_torque_law_is_the_numpy_torque_law_to_round_off(principal, euler, omega, gain):
    inertia = _body(principal, euler)
    expected = metriplectic_torque(np.array(omega), inertia, gain)
    got = metriplectic_torque_floats(tuple(omega), inertia, gain)
    assert all(type(value) is float for value in got)
    # both evaluate gain·(ω² L − (ω·L) ω): round-off of the terms before they cancel
    scale = abs(gain) * float(np.dot(omega, omega)) * np.linalg.norm(
        inertia.angular_momentum(omega))
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=2e-15 * scale)
    np.testing.assert_allclose(inertia.angular_momentum_floats(omega),
                               inertia.angular_momentum(omega), rtol=0.0,
                               atol=1e-15 * np.abs(inertia.matrix).max() * np.linalg.norm(omega))


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_metriplectic_flow_conserves_energy(principal, euler, momentum, gain):
    inertia = _body(principal, euler)
    momentum = np.array(momentum)
    omega = inertia.angular_velocity(momentum)
    rate = MetriplecticField(inertia, gain)(momentum)
    size = np.linalg.norm(momentum) * np.linalg.norm(omega) * (1.0 + abs(gain) * omega @ omega)
    assert abs(rate @ omega) <= 1e-12 * size * np.linalg.norm(omega)  # dH/dt = ω·dL/dt


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_casimir_rate_has_the_sign_of_the_gain(principal, euler, momentum, gain):
    inertia = _body(principal, euler)
    momentum = np.array(momentum)
    rate = MetriplecticField(inertia, gain)(momentum)
    d_casimir = 2.0 * momentum @ rate
    omega = inertia.angular_velocity(momentum)
    size = abs(gain) * (omega @ omega) * (momentum @ momentum)  # before the cancellation
    assert d_casimir == pytest.approx(float(casimir_rate(momentum, inertia, gain)),
                                      abs=1e-12 * size + 1e-12 * np.linalg.norm(rate) *
                                      np.linalg.norm(momentum))
    assert np.sign(gain) * d_casimir >= -1e-12 * (size + np.linalg.norm(rate) *
                                                  np.linalg.norm(momentum))


def test_principal_axis_states_are_equilibria():
    inertia = _body([10.0, 5.0, 1.0], [0.4, -0.2, 0.9])
    field = MetriplecticField(inertia, 0.1)
    for k in range(3):
        momentum = 1.7 * inertia.principal_axes[:, k]
        np.testing.assert_allclose(field(momentum), 0.0, atol=1e-14)
    assert np.linalg.norm(field(np.array([1.0, 0.1, 0.1]))) > 1e-3


def test_torque_is_the_papers_formula_on_the_paper_body():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    omega = np.array([0.1, 0.02, 0.1])  # L(0) = (1, 0.1, 0.1)
    momentum = np.array([1.0, 0.1, 0.1])
    expected = 0.1 * ((omega @ omega) * momentum - (omega @ momentum) * omega)
    np.testing.assert_allclose(metriplectic_torque(omega, inertia, 0.1), expected, rtol=1e-15)


def test_torque_jacobian_matches_finite_differences():
    inertia = _body([4.0, 2.0, 1.0], [0.1, 0.2, 0.3])
    momentum = np.array([0.3, -0.8, 0.5])

    def torque(m):
        return metriplectic_torque(inertia.angular_velocity(m), inertia, -0.3)
    eps = 1e-6
    numeric = np.column_stack([(torque(momentum + eps * e) - torque(momentum - eps * e))
                               / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(metriplectic_torque_jacobian(momentum, inertia, -0.3), numeric,
                               atol=1e-9)


def test_target_axis_is_major_for_positive_and_minor_for_negative_gain():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    assert inertia.principal_moments[target_axis(inertia, 0.1)] == 10.0
    assert inertia.principal_moments[target_axis(inertia, -0.1)] == 1.0
    assert target_axis(inertia, 0.0) is None


def test_closed_loop_with_a_full_tensor_aligns_with_its_principal_axis():
    from msm_ros.physics.plant import RigidBodyPlant
    inertia = _body([10.0, 5.0, 1.0], [0.5, -0.4, 1.2])
    plant = RigidBodyPlant(inertia, np.array([0.4, 0.9, -0.3]), max_step=0.1)
    for _ in range(4000):
        plant.advance(metriplectic_torque(plant.angular_velocity, inertia, 0.5), 0.1)
    major = inertia.principal_axes[:, 2]
    cosine = abs(plant.momentum @ major) / np.linalg.norm(plant.momentum)
    assert np.degrees(np.arccos(min(cosine, 1.0))) < 0.01
    assert min(abs(plant.momentum)) > 0.05  # not a coordinate axis of the body frame
