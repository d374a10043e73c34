# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Gauss–Legendre: H to round-off, |L|² monotone, order 2s, agreement with scipy's DOP853."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import HeldTorqueField, RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])


@pytest.mark.parametrize('stages', [1, 2, 3])
def test_butcher_tableau_is_the_gauss_legendre_collocation(stages):
    method = GaussLegendre(stages)
    assert method.weights.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(method.matrix.sum(axis=1), method.nodes, atol=1e-15)
    # B(2s): the weights integrate polynomials up to degree 2s - 1 exactly
    for k in range(2 * stages):
        assert method.weights @ method.nodes ** k == pytest.approx(1.0 / (k + 1), abs=1e-14)


def test_energy_is_conserved_to_round_off_over_1e5_steps():
    field = MetriplecticLaw(PAPER, 0.1).field
    method = GaussLegendre(2)
    momentum = np.array([0.1, 0.1, 1.0])
    energy0 = PAPER.hamiltonian(momentum)
    worst = 0.0
    for k in range(100_000):
        momentum = method.step(field, momentum, 0.02).y
        if k % 1000 == 0:
            worst = max(worst, abs(PAPER.hamiltonian(momentum) - energy0) / energy0)
    worst = max(worst, abs(PAPER.hamiltonian(momentum) - energy0) / energy0)
    assert worst < 1e-12
    # and the run did move: L went from the minor to the major axis
    assert np.degrees(PAPER.axis_angles(momentum))[2] < 0.1


@pytest.mark.parametrize('gain', [0.3, -0.3])
def test_midpoint_rule_moves_casimir_monotonically_with_the_gain(gain):
    field = MetriplecticLaw(PAPER, gain).field
    method = GaussLegendre(1)
    momentum = np.array([0.6, 0.7, 0.4])
    casimir = [momentum @ momentum]
    for _ in range(2000):
        momentum = method.step(field, momentum, 0.05).y
        casimir.append(momentum @ momentum)
    steps = np.sign(gain) * np.diff(casimir)
    assert np.all(steps >= -1e-15 * casimir[0])
    assert np.sign(gain) * (casimir[-1] - casimir[0]) > 1e-3


@pytest.mark.parametrize('stages, h', [(2, 0.02), (3, 0.1)])
def test_matches_scipy_dop853_on_the_paper_case(stages, h):
    field = MetriplecticLaw(PAPER, 0.1).field
    momentum0 = np.array([1.0, 0.1, 0.1])
    end = 200.0
    reference = solve_ivp(lambda t, y: field(y), (0.0, end), momentum0, method='DOP853',
                          rtol=1e-11, atol=1e-14).y[:, -1]
    method, momentum = GaussLegendre(stages), momentum0
    for _ in range(int(round(end / h))):
        momentum = method.step(field, momentum, h).y
    assert np.max(np.abs(momentum - reference)) / np.linalg.norm(reference) < 1e-10


@pytest.mark.parametrize('stages', [1, 2])
def test_convergence_order_is_twice_the_stage_count(stages):
    field = MetriplecticLaw(PAPER, 0.5).field
    momentum0 = np.array([0.5, 0.8, 0.3])
    end = 4.0
    reference = solve_ivp(lambda t, y: field(y), (0.0, end), momentum0, method='DOP853',
                          rtol=1e-13, atol=1e-15).y[:, -1]
    errors = []
    for h in (0.1, 0.05):
        momentum, method = momentum0, GaussLegendre(stages)
        for _ in range(int(round(end / h))):
            momentum = method.step(field, momentum, h).y
        errors.append(np.linalg.norm(momentum - reference))
    assert np.log2(errors[0] / errors[1]) == pytest.approx(2 * stages, abs=0.3)


def test_plant_energy_audit_equals_the_held_torque_work():
    plant = RigidBodyPlant(PAPER, np.array([1.0, 0.1, 0.1]), max_step=0.05)
    rng = np.random.default_rng(3)
    for _ in range(200):
        plant.advance(rng.normal(scale=0.01, size=3), 0.1)
    change = plant.energy - plant.initial_energy
    assert abs(change) > 1e-4
    assert plant.servo_work == pytest.approx(change, rel=1e-11)


def test_held_torque_drift_is_first_order_in_the_period():
    drifts = []
    for period in (0.1, 0.01):
        plant = RigidBodyPlant(PAPER, np.array([0.1, 0.1, 1.0]), max_step=period)
        for _ in range(int(round(400.0 / period))):
            plant.advance(MetriplecticLaw(PAPER, 0.1).torque(plant.angular_velocity), period)
        drifts.append((plant.energy - plant.initial_energy) / plant.initial_energy)
        # the leading-order sampling estimate predicts the drift within 20 %
        assert plant.work_estimate == pytest.approx(plant.energy - plant.initial_energy, rel=0.2)
    assert drifts[0] / drifts[1] == pytest.approx(10.0, rel=0.2)


def test_held_torque_field_is_eulers_equations_plus_the_torque():
    torque = np.array([0.01, -0.02, 0.03])
    field = HeldTorqueField(PAPER, torque)
    momentum = np.array([0.2, 0.4, -0.1])
    np.testing.assert_allclose(field(momentum) - torque,
                               np.cross(momentum, PAPER.angular_velocity(momentum)), atol=1e-16)
