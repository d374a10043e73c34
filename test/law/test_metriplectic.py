# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The law object (eq. tau.servo.L): no power, Casimir moved with the gain's sign, its float
fast paths equal to the numpy ones, target axis, decay rate and the paper's axis names."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msm_ros.errors import InertiaError
from msm_ros.law.metriplectic import MetriplecticField, MetriplecticLaw
from msm_ros.physics import kernels
from msm_ros.physics.plant import HeldTorqueField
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
    torque = MetriplecticLaw(inertia, gain).torque(omega)
    # relative to the size of the terms that cancel: |gain| ω² |L| |ω|
    scale = abs(gain) * (omega @ omega) * np.linalg.norm(inertia.angular_momentum(omega))
    assert abs(torque @ omega) <= 1e-12 * scale * np.linalg.norm(omega)


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_float_torque_law_is_the_numpy_torque_law_to_round_off(principal, euler, omega, gain):
    inertia = _body(principal, euler)
    law = MetriplecticLaw(inertia, gain)
    expected = law.torque(np.array(omega))
    got = law.torque_floats(tuple(omega))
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
    rate = MetriplecticField(MetriplecticLaw(inertia, gain))(momentum)
    size = np.linalg.norm(momentum) * np.linalg.norm(omega) * (1.0 + abs(gain) * omega @ omega)
    assert abs(rate @ omega) <= 1e-12 * size * np.linalg.norm(omega)  # dH/dt = ω·dL/dt


@settings(max_examples=300, deadline=None)
@given(moments, angles, vectors, gains)
def test_casimir_rate_has_the_sign_of_the_gain(principal, euler, momentum, gain):
    inertia = _body(principal, euler)
    momentum = np.array(momentum)
    law = MetriplecticLaw(inertia, gain)
    rate = law.field(momentum)
    d_casimir = 2.0 * momentum @ rate
    omega = inertia.angular_velocity(momentum)
    size = abs(gain) * (omega @ omega) * (momentum @ momentum)  # before the cancellation
    assert d_casimir == pytest.approx(float(law.casimir_rate(momentum)),
                                      abs=1e-12 * size + 1e-12 * np.linalg.norm(rate) *
                                      np.linalg.norm(momentum))
    assert np.sign(gain) * d_casimir >= -1e-12 * (size + np.linalg.norm(rate) *
                                                  np.linalg.norm(momentum))


def test_principal_axis_states_are_equilibria():
    inertia = _body([10.0, 5.0, 1.0], [0.4, -0.2, 0.9])
    field = MetriplecticLaw(inertia, 0.1).field
    for k in range(3):
        momentum = 1.7 * inertia.principal_axes[:, k]
        np.testing.assert_allclose(field(momentum), 0.0, atol=1e-14)
    assert np.linalg.norm(field(np.array([1.0, 0.1, 0.1]))) > 1e-3


def test_torque_is_the_papers_formula_on_the_paper_body():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    omega = np.array([0.1, 0.02, 0.1])  # L(0) = (1, 0.1, 0.1)
    momentum = np.array([1.0, 0.1, 0.1])
    expected = 0.1 * ((omega @ omega) * momentum - (omega @ momentum) * omega)
    law = MetriplecticLaw(inertia, 0.1)
    np.testing.assert_allclose(law.torque(omega), expected, rtol=1e-15)
    np.testing.assert_allclose(law.torque_of_momentum(momentum), expected, rtol=1e-14)


def test_torque_jacobian_matches_finite_differences():
    inertia = _body([4.0, 2.0, 1.0], [0.1, 0.2, 0.3])
    momentum = np.array([0.3, -0.8, 0.5])
    law = MetriplecticLaw(inertia, -0.3)
    torque = law.torque_of_momentum
    eps = 1e-6
    numeric = np.column_stack([(torque(momentum + eps * e) - torque(momentum - eps * e))
                               / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(law.jacobian(momentum), numeric, atol=1e-9)


def test_target_axis_is_major_for_gain_above_0_minor_below():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    assert inertia.principal_moments[MetriplecticLaw(inertia, 0.1).target_axis] == 10.0
    assert inertia.principal_moments[MetriplecticLaw(inertia, -0.1).target_axis] == 1.0
    assert MetriplecticLaw(inertia, 0.0).target_axis is None
    assert MetriplecticLaw(inertia, 0.1).target.label == 'L(1) (major, I = 10 kg·m²)'
    assert MetriplecticLaw(inertia, -0.1).target.label == 'L(3) (minor, I = 1 kg·m²)'
    assert MetriplecticLaw(inertia, 0.0).target is None


def test_full_tensor_loop_aligns_with_its_principal_axis():
    from msm_ros.physics.plant import RigidBodyPlant
    inertia = _body([10.0, 5.0, 1.0], [0.5, -0.4, 1.2])
    plant = RigidBodyPlant(inertia, np.array([0.4, 0.9, -0.3]), max_step=0.1)
    law = MetriplecticLaw(inertia, 0.5)
    for _ in range(4000):
        plant.advance(law.torque(plant.angular_velocity), 0.1)
    major = inertia.principal_axes[:, 2]
    cosine = abs(plant.momentum @ major) / np.linalg.norm(plant.momentum)
    assert np.degrees(np.arccos(min(cosine, 1.0))) < 0.01
    assert min(abs(plant.momentum)) > 0.05  # not a coordinate axis of the body frame


def test_kernel_work_estimate_equals_the_numpy_estimate():
    tilted = InertiaTensor.from_values([[4.0, 0.3, -0.2], [0.3, 2.0, 0.1], [-0.2, 0.1, 1.0]])
    rng = np.random.default_rng(5)
    for _ in range(10):
        momentum, torque = rng.normal(size=3), 0.01 * rng.normal(size=3)
        held = HeldTorqueField(tilted, torque)
        expected = float(held.work_estimate(momentum, 0.1))
        got = kernels.work_estimate(*held.kernel_arrays, momentum, 0.5 * 0.1 ** 2)
        assert got == pytest.approx(expected, rel=1e-14, abs=1e-18)


def test_work_estimate_predicts_the_h_error_of_a_held_step():
    from msm_ros.physics.plant import RigidBodyPlant
    inertia = _body([10.0, 5.0, 1.0], [0.3, 0.2, -0.5])
    law = MetriplecticLaw(inertia, 0.4)
    momentum = np.array([0.8, -0.5, 0.3])
    for period in (0.02, 0.01):
        plant = RigidBodyPlant(inertia, momentum, max_step=period / 20)
        plant.advance(law.torque_of_momentum(momentum), period)
        predicted = float(law.work_estimate(momentum, period))
        assert plant.work_estimate == pytest.approx(predicted, rel=1e-12)
        # ΔH = ½h² τ·ω̇ + O(h³): the prediction carries the energy error to a few percent
        assert plant.energy - plant.initial_energy == pytest.approx(predicted, rel=0.05)


@pytest.mark.parametrize('gain', [0.1, -0.1])
def test_decay_rate_in_momentum_and_in_energy_form_agree(gain):
    """ω_f² = (|L_f|/I_t)² with |L_f|² = 2H·I_t is the bag analysis' ω_f² = 2H/I_t."""
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    law = MetriplecticLaw(inertia, gain)
    energy = 0.056
    moment = law.target.moment
    others = [m for m in (10.0, 5.0, 1.0) if m != moment]
    energy_form = abs(gain) * 2.0 * energy / moment * sum(abs(moment - m) / m for m in others)
    assert law.target_momentum_norm(energy) == pytest.approx(np.sqrt(2.0 * energy * moment))
    assert law.decay_rate(law.target_momentum_norm(energy)) == pytest.approx(energy_form,
                                                                             rel=1e-12)
    assert MetriplecticLaw(inertia, 0.0).decay_rate(1.0) is None


def test_axes_are_named_as_the_paper_ties_sharing_a_role():
    tilted = _body([1.0, 10.0, 5.0], [0.4, -0.2, 0.9])
    assert [(a.name, a.role, round(a.moment, 9)) for a in tilted.paper_axes] == [
        ('L(1)', 'major', 10.0), ('L(2)', 'intermediate', 5.0), ('L(3)', 'minor', 1.0)]
    assert [a.index for a in tilted.paper_axes] == [2, 1, 0]
    assert tilted.by_paper_axis([0.1, 0.2, 0.3]) == {'L(1)': 0.3, 'L(2)': 0.2, 'L(3)': 0.1}
    oblate = InertiaTensor.from_values([5.0, 1.0, 5.0])
    assert [(a.name, a.role) for a in oblate.paper_axes] == [
        ('L(1)', 'major'), ('L(2)', 'major'), ('L(3)', 'minor')]
    prolate = InertiaTensor.from_values([1.0, 5.0, 1.0])
    assert [a.role for a in prolate.paper_axes] == ['major', 'minor', 'minor']
    assert {a.role for a in InertiaTensor.from_values([2.0, 2.0, 2.0]).paper_axes} == {
        'isotropic'}
    with pytest.raises(IndexError, match='got 3'):
        tilted.principal_axis(3)


# -- batches: one function serves one body and B bodies -------------------------------------
BATCH_MOMENTS = np.array([10.0, 5.0, 1.0]) * np.random.default_rng(3).uniform(0.5, 1.5, (32, 3))
BATCH_OMEGA = np.random.default_rng(4).normal(size=(32, 3))


def test_batch_of_principal_tensors_maps_each_row_as_its_body():
    batch = InertiaTensor.principal(BATCH_MOMENTS)
    momentum = batch.angular_momentum(BATCH_OMEGA)
    assert batch.batch == 32
    for b, moments in enumerate(BATCH_MOMENTS):
        one = InertiaTensor.from_values(moments)
        assert momentum[b].tolist() == list(one.angular_momentum_floats(BATCH_OMEGA[b]))
        assert batch.angular_velocity(momentum)[b].tolist() == list(
            one.angular_velocity_floats(momentum[b]))
        assert batch.euler_rhs(momentum, BATCH_OMEGA)[b].tolist() == list(
            kernels.euler_field(one.inverse, BATCH_OMEGA[b], *momentum[b]))
        assert batch.hamiltonian(momentum)[b] == pytest.approx(one.hamiltonian(momentum[b]),
                                                               rel=1e-15)
        assert batch.principal_moments[b].tolist() == one.principal_moments.tolist()
        assert np.allclose(batch.axis_angles(momentum)[b], one.axis_angles(momentum[b]),
                           rtol=0.0, atol=1e-15)


def test_batch_tensor_refuses_non_positive_moment_naming_body():
    bad = BATCH_MOMENTS.copy()
    bad[7, 1] = -1.0
    with pytest.raises(InertiaError, match=r'body 7'):
        InertiaTensor.principal(bad)
    with pytest.raises(InertiaError, match=r'shape \(B, 3\)'):
        InertiaTensor.principal(BATCH_MOMENTS.ravel())


@pytest.mark.parametrize('per_body', [True, False], ids=['gain per body', 'one gain'])
def test_batch_torque_law_is_each_body_s_float_law_bit_for_bit(per_body):
    gains = np.random.default_rng(5).uniform(-1.0, 1.0, 32) if per_body else 0.3
    torque = MetriplecticLaw(InertiaTensor.principal(BATCH_MOMENTS), gains).torque(BATCH_OMEGA)
    for b, moments in enumerate(BATCH_MOMENTS):
        gain = float(gains[b]) if per_body else gains
        law = MetriplecticLaw(InertiaTensor.from_values(moments), gain)
        assert torque[b].tolist() == list(law.torque_floats(BATCH_OMEGA[b].tolist()))


def test_batch_decay_rates_are_each_body_s_at_its_target():
    gains = np.array([0.1, -0.1, 0.0, 0.5] * 8)
    batch = InertiaTensor.principal(BATCH_MOMENTS)
    energy = batch.hamiltonian(batch.angular_momentum(BATCH_OMEGA))
    rates = MetriplecticLaw(batch, gains).decay_rates(energy)
    for b, moments in enumerate(BATCH_MOMENTS):
        law = MetriplecticLaw(InertiaTensor.from_values(moments), float(gains[b]))
        norm = law.target_momentum_norm(float(energy[b]))
        if norm is None:
            assert np.isnan(rates[b])
        else:
            assert rates[b] == pytest.approx(law.decay_rate(norm), rel=1e-14)
            assert rates[b] > 0.0  # both targets are stable
