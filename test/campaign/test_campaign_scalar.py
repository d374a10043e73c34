# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The scalar reference runner is the nodes' loop: msm_paper's numbers and msm_graph's rows."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from msm_ros.campaign.batch import run_batch
from msm_ros.campaign.plots import linear_time_to_aligned
from msm_ros.campaign.scalar import (
    controller_overrides,
    node_values,
    run_case,
    simulator_overrides,
)
from msm_ros.campaign.schema import Case


def test_paper_case_1_ends_as_msm_paper_s_graph_row():
    """docs/physics.md, fig 1–2, graph: final L (1.058333, -0.000035, -0.000022), H drift
    6.2e-05; the alignment is that of msm_graph's summary (benchmarks/results.json)."""
    row = run_case(Case(gain=0.1, initial_angular_momentum=(1.0, 0.1, 0.1), duration=1500.0))
    final = [row['final_L1'], row['final_L2'], row['final_L3']]
    assert final == pytest.approx([1.058333, -0.000035, -0.000022], abs=5e-7)
    assert row['relative_energy_drift'] == pytest.approx(6.2e-05, abs=5e-7)
    assert row['final_alignment_deg'] == pytest.approx(0.0022283552685011666, rel=1e-12)
    assert row['aligned'] == 1.0 and row['steps'] == 15000.0
    # the sampled loop reaches 1° a little before the continuous law's 517.4 s
    assert 480.0 < row['time_to_aligned'] < 517.4
    assert row['predicted_decay_rate'] == pytest.approx(0.01120, abs=5e-6)


def test_case_fields_become_the_node_parameters_they_stand_for():
    case = Case(model_inertia=(11.0, 5.0, 1.0), mounting_error=(0.0, 0.0, np.pi / 2),
                control_period=0.2, dt=0.05, actuation='magnetorquer', gyro_bias=(1e-3, 0, 0))
    simulator, controller = node_values(case)
    assert controller['inertia'].principal_moments.tolist() == [1.0, 5.0, 11.0]
    assert simulator['inertia'].principal_moments.tolist() == [1.0, 5.0, 10.0]
    assert simulator['sensor_to_body'].rotation.as_quat() == pytest.approx(
        [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)])
    assert controller['sensor_to_body'].identity  # the controller does not know the error
    assert controller['gyro_bias'] == [0.0, 0.0, 0.0] and simulator['gyro_bias'] == [1e-3, 0, 0]
    assert (controller['hold_period'], controller['hold_step']) == (0.2, 0.05)
    assert (controller['actuation'], simulator['actuation']) == ('magnetorquer',
                                                                  'magnetorquer')


def test_latency_holds_previous_command_for_delayed_periods():
    delayed = run_case(Case(duration=20.0, latency=0.3))
    prompt = run_case(Case(duration=20.0))
    assert delayed['steps'] == prompt['steps'] == 200.0
    assert delayed['final_L2'] != prompt['final_L2']
    # no torque before the first delayed sample arrives: the first 3 periods are free
    free = run_case(Case(duration=0.3, latency=0.3))
    assert free['peak_torque'] == 0.0 and free['relative_energy_drift'] == pytest.approx(0.0,
                                                                                         abs=1e-15)


GRAPH_ROWS = [
    Case(duration=40.0, gain=0.5),
    Case(duration=40.0, gain=0.5, gyro_noise_std=2e-3, seed=17, gyro_bias=(1e-3, 0.0, -5e-4),
         mounting_error=(0.01, -0.02, 0.0), model_inertia=(10.5, 5.0, 0.9)),
    Case(duration=40.0, gain=-0.4, control_period=0.2, dt=0.05, torque_limit=5e-3,
         energy_conserving_hold=True),
    Case(duration=40.0, gain=0.5, actuation='magnetorquer', control_period=0.5, dt=0.5,
         dipole_limit=40.0),
]


@pytest.mark.dds
@pytest.mark.parametrize('case', GRAPH_ROWS, ids=['plain', 'sensor_errors', 'hold_limit',
                                                  'magnetorquer'])
def test_sweep_row_via_msm_graph_ends_on_engines_momentum(tmp_path, case):
    params = {'/simulator': {'ros__parameters': {**simulator_overrides(case),
                                                 'mode': 'lockstep',
                                                 'lockstep_timeout': 30.0}},
              '/msm_controller': {'ros__parameters': controller_overrides(case)}}
    path, summary = tmp_path / 'params.yaml', tmp_path / 'summary.json'
    path.write_text(json.dumps(params))  # YAML ⊃ JSON
    result = subprocess.run([sys.executable, '-m', 'msm_ros.nodes.graph', '--no-record',
                             '--params-file', str(path), '--summary-json', str(summary)],
                            capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    graph = json.loads(summary.read_text())
    row, (batch,) = run_case(case), run_batch([case])
    assert graph['missed_replies'] == 0 and graph['steps'] == row['steps'] == batch['steps']
    final = np.array([row['final_L1'], row['final_L2'], row['final_L3']])
    # the same objects in the same order: the same bits (the issue asks for 1e-9)
    assert final.tolist() == graph['angular_momentum']
    assert row['relative_energy_drift'] == pytest.approx(graph['relative_energy_drift'],
                                                         rel=1e-9, abs=1e-15)
    # the vectorized engine: the 1e-9 in final L (bit for bit but for the hold)
    reference = np.array(graph['angular_momentum'])
    batch_final = np.array([batch['final_L1'], batch['final_L2'], batch['final_L3']])
    assert np.max(np.abs(batch_final - reference)) <= 1e-9 * np.linalg.norm(reference)
    assert batch['relative_energy_drift'] == pytest.approx(graph['relative_energy_drift'],
                                                           rel=1e-6, abs=1e-14)


@pytest.mark.parametrize(('gain', 'initial'), [
    (0.5, (1.0, 0.0875, 0.0)), (0.5, (1.0, 0.0, 0.0875)),
    (-0.5, (0.0875, 0.0, 1.0)), (-0.5, (0.0, 0.0875, 1.0))])
def test_time_to_1deg_near_axis_is_linear_settling_time(gain, initial):
    """5° off the target axis, along either other axis: ln(|δ₀|/(a_min θ₁²))/r."""
    case = Case(gain=gain, duration=300.0, control_period=0.05, initial_angular_momentum=initial)
    row = run_case(case)
    predicted = linear_time_to_aligned(case, row['predicted_decay_rate'])
    assert row['time_to_aligned'] == pytest.approx(predicted, rel=0.05)
