# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Torque allocation (pure): minimum norm, availability, common-factor saturation, rank deficiency,
and the paper's case 1 closed through the allocator and a pure plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msm_ros.errors import ConfigError
from msm_ros.law.convergence import alignment_angles
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque, hold_integral
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.allocation import ActuatorSet, Allocator, axes_of, common_scale
from msm_ros.servo.magnetorquer import workless_magnetic_torque

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
LAW = MetriplecticLaw(SIGMA, 0.1)
CASE_1 = (1.0, 0.1, 0.1)


def pyramid(elevation_deg: float = 30.0) -> np.ndarray:
    """Four wheels on a pyramid: azimuths 0, 90, 180, 270°, tilted ``elevation`` above x-y."""
    e = math.radians(elevation_deg)
    return axes_of([(math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e))
                    for a in np.radians([0.0, 90.0, 180.0, 270.0])])


GEOMETRIES = {
    'orthogonal-3': np.eye(3),
    'pyramid-4': pyramid(),
    'redundant-6': np.random.default_rng(6).normal(size=(3, 6)),
}


def lagrange_truth(axes: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """min |u| subject to A u = τ by the Lagrange conditions: u = Aᵀλ, A Aᵀλ = τ."""
    return axes.T @ np.linalg.solve(axes @ axes.T, torque)


@pytest.mark.parametrize('name', GEOMETRIES)
def test_commands_are_the_minimum_norm_delivery_of_the_torque(name):
    axes = GEOMETRIES[name]
    allocator = Allocator(ActuatorSet.from_values(axes, 100.0))
    for torque in np.random.default_rng(1).normal(size=(20, 3)):
        result = allocator.allocate(torque)
        truth = lagrange_truth(axes, torque)
        np.testing.assert_allclose(result.commands, truth, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(axes @ result.commands, torque, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(result.delivered, torque, rtol=0.0, atol=1e-12)
        assert result.saturation == 1.0 and result.rank == 3 and result.reason is None
        assert np.max(np.abs(result.unallocated)) < 1e-12


def test_a_positive_command_pushes_along_its_axis():
    axes = axes_of([(0.0, 0.0, 2.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)])  # 2 N·m per unit on z
    result = Allocator(ActuatorSet.from_values(axes, 10.0)).allocate([0.0, 0.0, 1.0])
    np.testing.assert_allclose(result.commands, [0.5, 0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize('failed', range(4))
def test_others_deliver_the_torque_with_one_of_four_unavailable(failed):
    axes = pyramid()
    allocator = Allocator(ActuatorSet.from_values(axes, 100.0))
    available = [i != failed for i in range(4)]
    torque = np.array([0.3, -0.2, 0.5])
    result = allocator.allocate(torque, available)
    assert result.commands[failed] == 0.0 and result.unavailable == (failed,)
    keep = [i for i in range(4) if i != failed]
    np.testing.assert_allclose(result.commands[keep], lagrange_truth(axes[:, keep], torque),
                               rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(result.delivered, torque, rtol=0.0, atol=1e-12)
    assert result.utilisation[failed] == 0.0


@settings(max_examples=200, deadline=None)
@given(omega=st.lists(st.floats(-2.0, 2.0).map(lambda v: round(v, 6)), min_size=3, max_size=3)
       .map(np.array).filter(lambda w: np.linalg.norm(w) > 1e-3), limit=st.floats(1e-4, 1e-2))
def test_one_factor_saturation_keeps_torque_parallel_workless(omega, limit):
    torque = LAW.torque(omega)
    size = float(np.linalg.norm(torque)) * float(np.linalg.norm(omega))
    allocator = Allocator(ActuatorSet.from_values(GEOMETRIES['redundant-6'], limit))
    result = allocator.allocate(torque)
    assert np.all(np.abs(result.commands) <= limit)
    # the request is ⊥ ω to its own round-off; the delivery adds at most 1e-12 |τ||ω|
    assert abs(float(result.delivered @ omega)) <= abs(float(torque @ omega)) + 1e-12 * size
    np.testing.assert_allclose(result.delivered, result.saturation * torque, rtol=0.0,
                               atol=1e-12 * np.linalg.norm(torque))
    if result.saturated:
        assert math.isclose(float(np.max(result.utilisation)), 1.0, rel_tol=1e-12)


def test_per_actuator_clipping_turns_the_torque_and_does_work():
    axes = GEOMETRIES['redundant-6']
    omega = np.array([0.3, -0.4, 0.5])
    torque = LAW.torque(omega)
    actuators = ActuatorSet.from_values(axes, 0.2 * np.max(np.abs(lagrange_truth(axes, torque))))
    ideal = Allocator(ActuatorSet.from_values(axes, 1e6)).allocate(torque).commands
    clipped, which = actuators.applied_torque(ideal)
    scaled = Allocator(actuators).allocate(torque)
    assert which.any()
    work = abs(float(clipped @ omega)) / (np.linalg.norm(clipped) * np.linalg.norm(omega))
    assert work > 1e-3  # the clipped torque is visibly off the plane ⊥ ω
    applied, none = actuators.applied_torque(scaled.commands)
    assert not none.any()
    np.testing.assert_allclose(applied, scaled.delivered, rtol=0.0, atol=1e-15)


def test_plant_model_with_its_own_axes_models_mounting_error():
    allocator = Allocator(ActuatorSet.from_values(np.eye(3), 1.0))
    tilted = ActuatorSet.from_values(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.01],
                                               [0.0, -0.01, 1.0]]), 1.0)
    result = allocator.allocate([0.0, 0.5, 0.0])
    applied, _ = tilted.applied_torque(result.commands, available=[True, True, True])
    np.testing.assert_allclose(applied, [0.0, 0.5, -0.005], atol=1e-15)
    failed, _ = tilted.applied_torque(result.commands, available=[True, False, True])
    np.testing.assert_allclose(failed, [0.0, 0.0, 0.0], atol=1e-15)


def test_rank_deficient_set_delivers_projection_reports_rest():
    axes = axes_of([(1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 2.0, 0.0)])  # all in the x-y plane
    torque = np.array([0.4, -0.3, 0.25])
    result = Allocator(ActuatorSet.from_values(axes, 10.0)).allocate(torque)
    truth = np.linalg.lstsq(axes, torque, rcond=None)[0]  # minimum-norm least squares
    np.testing.assert_allclose(result.commands, truth, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(result.delivered, [0.4, -0.3, 0.0], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(result.unallocated, [0.0, 0.0, 0.25], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(result.unreachable, result.unallocated, rtol=0.0, atol=1e-15)
    assert result.rank == 2


def test_workless_rank_deficient_set_is_magnetorquer_projection():
    field = np.array([2e-5, -1e-5, 3e-5])
    plane = np.linalg.svd(field.reshape(1, 3))[2][1:].T  # two axes spanning the plane ⊥ B
    omega = np.array([0.1, 0.3, -0.2])
    torque = LAW.torque(omega)
    allocator = Allocator(ActuatorSet.from_values(plane, 10.0))
    plain = allocator.allocate(torque)
    workless = allocator.allocate(torque, omega=omega)
    size = np.linalg.norm(torque) * np.linalg.norm(omega)
    assert abs(float(plain.delivered @ omega)) > 1e-2 * size  # the plain projection does work
    assert abs(float(workless.delivered @ omega)) < 1e-15
    expected, _ = workless_magnetic_torque(torque, field, omega)
    np.testing.assert_allclose(workless.delivered, expected, rtol=0.0, atol=1e-15)


def test_no_available_actuator_gives_zero_all_unallocated():
    allocator = Allocator(ActuatorSet.from_values(pyramid(), 1.0))
    result = allocator.allocate([0.1, 0.2, 0.3], [False] * 4)
    assert result.reason == 'no actuator available' and result.rank == 0
    np.testing.assert_array_equal(result.commands, np.zeros(4))
    np.testing.assert_array_equal(result.unallocated, [0.1, 0.2, 0.3])
    assert result.unavailable == (0, 1, 2, 3)


def test_non_finite_request_or_rate_gives_zero_with_a_reason():
    allocator = Allocator(ActuatorSet.from_values(np.eye(3)[:, :2], 1.0))
    result = allocator.allocate([0.1, math.nan, 0.0])
    assert 'non-finite torque' in result.reason
    np.testing.assert_array_equal(result.commands, np.zeros(2))
    result = allocator.allocate([0.1, 0.2, 0.0], omega=[0.0, math.inf, 1.0])
    assert 'non-finite or malformed omega' in result.reason
    np.testing.assert_array_equal(result.commands, np.zeros(2))


def test_pseudo_inverse_is_computed_once_per_availability_mask():
    allocator = Allocator(ActuatorSet.from_values(pyramid(), 1.0))
    first = allocator.solver()
    assert allocator.solver([True] * 4) is first
    allocator.allocate([0.1, 0.0, 0.0], [True, False, True, True])
    assert len(allocator.solver_cache) == 2


@pytest.mark.parametrize('axes, limits, match', [
    (np.eye(2), 1.0, 'actuator_axes must be 3 × N'),
    (np.ones(7), 1.0, 'actuator_axes must be 3 × N'),
    ([[1.0, math.nan], [0.0, 1.0], [0.0, 0.0]], 1.0, 'actuator_axes must be finite'),
    (axes_of([(1.0, 0.0, 0.0), (0.0, 0.0, 0.0)]), 1.0, r'column\(s\) \[1\] are zero'),
    (np.eye(3), [1.0, 2.0], 'needs 3 values'),
    (np.eye(3), [1.0, 0.0, 2.0], r'finite and > 0, got \[1.0, 0.0, 2.0\]'),
    (np.eye(3), [1.0, math.inf, 2.0], 'finite and > 0'),
])
def test_bad_actuator_configuration_is_refused_naming_the_value(axes, limits, match):
    with pytest.raises(ConfigError, match=match):
        ActuatorSet.from_values(axes, limits)


def test_flat_axes_are_read_row_major():
    actuators = ActuatorSet.from_values([1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1], 1.0)
    np.testing.assert_array_equal(actuators.axes[:, 3], [1.0, 1.0, 1.0])


def test_an_availability_mask_of_bad_shape_or_type_is_refused():
    allocator = Allocator(ActuatorSet.from_values([1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1], 1.0))
    with pytest.raises(ConfigError, match='available needs 4 booleans'):
        allocator.allocate([0.0, 0.0, 0.0], [True, False])
    with pytest.raises(ConfigError, match='available must hold booleans'):
        allocator.allocate([0.0, 0.0, 0.0], [True, 'no', True, True])


def test_common_scale_is_the_smallest_ratio_or_one_within_limits():
    assert common_scale(np.array([1.0, -4.0, 2.0]), np.array([2.0, 2.0, 1.0])) == 0.5
    assert common_scale(np.array([0.5, 0.5]), 1.0) == 1.0


# --- closed loop: the paper's case 1 through the allocator and the pure plant --------------

PERIOD = 0.1


def time_within(angles, threshold):
    """First sample time (s) after which the angle stays ≤ threshold; None if it ends above."""
    above = np.flatnonzero(angles > threshold)
    if above.size and above[-1] == angles.size - 1:
        return None
    return PERIOD * (above[-1] + 1 if above.size else 0)


def run(duration, allocator=None, plant_actuators=None, available=lambda t: None):
    """Sample ω, τ = MSM torque, allocate (or not: the wrench path), hold τ for PERIOD."""
    plant = RigidBodyPlant(SIGMA, np.array(CASE_1), PERIOD)
    momenta, peak = [plant.momentum], 0.0
    for _ in range(int(round(duration / PERIOD))):
        torque = LAW.torque(plant.angular_velocity)
        if allocator is not None:
            result = allocator.allocate(torque, available(plant.time))
            peak = max(peak, float(np.max(np.abs(result.commands))))
            torque, _ = plant_actuators.applied_torque(result.commands, available(plant.time))
        plant.advance(torque, PERIOD)
        momenta.append(plant.momentum)
    momenta = np.array(momenta)
    angles = np.degrees(alignment_angles(momenta, SIGMA, 2))
    energy = SIGMA.hamiltonian(momenta)
    return {'plant': plant, 'norm': float(np.linalg.norm(plant.momentum)), 'peak': peak,
            'time_to_1deg': time_within(angles, 1.0),
            'final_deg': float(angles[-1]),
            'drift': float(np.max(np.abs(energy / energy[0] - 1.0)))}


@pytest.fixture(scope='module')
def unsaturated():
    actuators = ActuatorSet.from_values(pyramid(), 10.0)
    return run(1500.0), run(1500.0, Allocator(actuators), actuators)


def test_case_1_via_allocator_ends_at_wrench_path_momentum(unsaturated):
    wrench, allocated = unsaturated
    assert wrench['final_deg'] < 0.01  # converged
    assert abs(allocated['norm'] - wrench['norm']) < 1e-9
    assert allocated['peak'] < 10.0  # nothing saturated


def test_case_1_at_20_percent_limits_is_slower_not_more_drift(unsaturated):
    _, allocated = unsaturated
    actuators = ActuatorSet.from_values(pyramid(), 0.2 * allocated['peak'])
    limited = run(1500.0, Allocator(actuators), actuators)
    assert limited['time_to_1deg'] is not None and limited['final_deg'] < 0.1
    assert limited['time_to_1deg'] > allocated['time_to_1deg'] + 10.0
    assert limited['drift'] <= allocated['drift']
    assert abs(limited['plant'].servo_work) <= abs(allocated['plant'].servo_work)


def test_one_of_four_failing_mid_run_still_converges(unsaturated):
    _, allocated = unsaturated
    actuators = ActuatorSet.from_values(pyramid(), 10.0)
    failing = run(1500.0, Allocator(actuators), actuators,
                  available=lambda t: [True, t < 200.0, True, True])
    assert failing['final_deg'] < 0.01
    assert abs(failing['norm'] - allocated['norm']) < 1e-9


@settings(max_examples=100, deadline=None)
@given(omega=st.lists(st.floats(-1.0, 1.0).map(lambda v: round(v, 6)), min_size=3, max_size=3)
       .map(np.array).filter(lambda w: np.linalg.norm(w) > 1e-3),
       limit=st.sampled_from([1e-4, 1e-2, 1e3]), name=st.sampled_from(sorted(GEOMETRIES)))
def test_hold_torque_stays_workless_through_the_allocator(omega, limit, name):
    # the held torque is ⊥ W = ∫ω dt over the hold, not ⊥ ω; saturated or not, the delivered
    # torque is the request times one factor, so τ·W = 0 survives to round-off
    momentum = SIGMA.angular_momentum(omega)
    held = energy_conserving_torque(momentum, LAW.torque(omega), SIGMA, 0.1, 0.05)
    window = hold_integral(momentum, held, SIGMA, 0.1, 0.05)
    size = float(np.linalg.norm(held)) * float(np.linalg.norm(window))
    assert abs(float(held @ window)) <= 1e-12 * size
    result = Allocator(ActuatorSet.from_values(GEOMETRIES[name], limit)).allocate(held)
    assert 0.0 < result.saturation <= 1.0
    np.testing.assert_allclose(result.delivered, result.saturation * held, rtol=0.0,
                               atol=1e-12 * np.linalg.norm(held))
    assert abs(float(result.delivered @ window)) <= 1e-12 * result.saturation * size
