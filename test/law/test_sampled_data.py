# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The energy-conserving hold (msm_ros.law.sampled_data): drift, order, Casimir sign,
latency."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from msm_ros.apps.paper import CASES, graph_params, run_continuous
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque, hold_integral, simulate_hold
from msm_ros.physics.rigid_body import InertiaTensor
from support.paths import executable

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
LAW = MetriplecticLaw(SIGMA, 0.1)
INITIAL = (0.1, 0.1, 1.0)  # the measurement case


def _drift(plant) -> float:
    return (plant.energy - plant.initial_energy) / plant.initial_energy


def test_projected_torque_does_no_work_over_the_predicted_hold():
    momentum = np.array([0.3, -0.8, 1.1])
    torque = LAW.torque_of_momentum(momentum)
    held = energy_conserving_torque(momentum, torque, SIGMA, 0.1)
    window = hold_integral(momentum, held, SIGMA, 0.1, 0.1)
    assert abs(held @ window) < 1e-16 * np.linalg.norm(held) * np.linalg.norm(window) * 10
    assert abs(torque @ window) > 1e-6 * np.linalg.norm(torque) * np.linalg.norm(window)
    assert np.linalg.norm(held - torque) < 0.1 * np.linalg.norm(torque)  # a small correction


def test_plain_hold_drift_is_first_order_in_the_period():
    coarse, _ = simulate_hold(INITIAL, LAW, 30.0, 0.1, 0.1)
    fine, _ = simulate_hold(INITIAL, LAW, 30.0, 0.05, 0.05)
    assert _drift(coarse) > 1e-4
    assert 1.6 < _drift(coarse) / _drift(fine) < 2.4


@pytest.mark.parametrize('gain', [0.1, -0.1])
def test_hold_removes_the_drift_and_the_casimir_still_moves(gain):
    law = MetriplecticLaw(SIGMA, gain)
    plant, norms = simulate_hold(INITIAL, law, 60.0, 0.1, 0.1, energy_conserving=True)
    assert abs(_drift(plant)) <= 1e-9
    steps = np.diff(norms)
    assert np.all(np.sign(gain) * steps >= -1e-15)  # |L|² moves with the sign of the gain
    _, continuous = run_continuous(np.array(INITIAL), law, 60.0)
    reference = np.linalg.norm(continuous[-1])  # the continuous law's |L| at 60 s
    assert abs(norms[-1] - reference) < 0.01 * abs(reference - norms[0])


def test_hold_residual_is_fourth_order_in_the_prediction_step():
    """The plant steps 0.01 s; the controller predicts with 0.1 s or 0.05 s steps."""
    coarse, _ = simulate_hold(INITIAL, LAW, 20.0, 0.1, 0.01, energy_conserving=True,
                              hold_step=0.1)
    fine, _ = simulate_hold(INITIAL, LAW, 20.0, 0.1, 0.01, energy_conserving=True,
                            hold_step=0.05)
    plain, _ = simulate_hold(INITIAL, LAW, 20.0, 0.1, 0.01)
    assert abs(_drift(coarse)) < 1e-3 * abs(_drift(plain))
    assert 11.0 < _drift(coarse) / _drift(fine) < 22.0


def test_known_latency_is_compensated_and_unknown_latency_drifts():
    d = 0.05
    unaware, _ = simulate_hold(INITIAL, LAW, 30.0, 0.1, 0.1, energy_conserving=True,
                               latency=d, compensate_latency=False)
    aware, _ = simulate_hold(INITIAL, LAW, 30.0, 0.1, 0.1, energy_conserving=True, latency=d)
    assert abs(_drift(unaware)) > 1e-4
    assert abs(_drift(aware)) <= 1e-9


@pytest.mark.dds
def test_graph_with_energy_conserving_hold_keeps_energy_to_1e_9(tmp_path):
    drifts = {}
    for conserving in (False, True):
        params, summary = tmp_path / f'{conserving}.yaml', tmp_path / f'{conserving}.json'
        params.write_text(graph_params(CASES[2], 20.0, 0.1, 0.1, conserving))
        subprocess.run([executable('msm_graph'), '--params-file', str(params), '--summary-json',
                        str(summary)], check=True, capture_output=True, timeout=300)
        result = json.loads(summary.read_text())
        assert result['missed_replies'] == 0
        drifts[conserving] = result['relative_energy_drift']
    assert abs(drifts[True]) <= 1e-9
    assert abs(drifts[False]) > 1e-5
