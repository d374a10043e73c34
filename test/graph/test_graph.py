# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_graph: runs the whole loop in one process, stops cleanly, prints the summary."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import pytest

from msm_ros.jit import ahead_of_time
from support.paths import executable

pytestmark = pytest.mark.dds


@pytest.fixture(scope='module')
def paper_run(tmp_path_factory):
    """msm_graph on the paper's scenario for 100 s: its stdout and summary.json."""
    folder = tmp_path_factory.mktemp('paper')
    out = folder / 'summary.json'
    result = subprocess.run(
        [executable('msm_graph'), '--summary-json', str(out), '--ros-args',
         '-p', 'simulator:duration:=100.0'], capture_output=True, text=True, timeout=300,
        cwd=folder)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout, json.loads(out.read_text())


def test_graph_runs_the_paper_scenario_to_its_duration(paper_run):
    _, summary = paper_run
    assert summary['time'] == 100.0 and summary['steps'] == 1000
    assert summary['missed_replies'] == 0


def test_graph_prints_the_summary_with_the_target_axis(paper_run):
    stdout, _ = paper_run
    assert 'msm_graph summary' in stdout
    assert 'target L(1) (major, I = 10 kg·m²)' in stdout


def test_summary_names_the_major_axis_and_the_moments(paper_run):
    _, summary = paper_run
    assert summary['target_axis'] == 'L(1)'  # gain +0.1 from config/msm.yaml: the major axis
    assert list(summary['principal_moments'].items()) == [('L(1)', 10.0), ('L(2)', 5.0),
                                                          ('L(3)', 1.0)]


def test_paper_scenario_shrinks_the_gap_to_the_major_axis_norm(paper_run):
    _, summary = paper_run
    # |L| grows monotonically towards √(2H·I₁) (the Casimir is the Lyapunov function; the
    # angle itself oscillates with the precession): from L(0) = (1, .1, .1) the gap shrinks
    gap0 = math.sqrt(2.0 * 0.056 * 10.0) - math.sqrt(1.02)
    gap = summary['target_momentum_norm'] - summary['momentum_norm']
    assert 0.0 < gap < 0.8 * gap0


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_graph_stops_on_a_signal_with_exit_0_and_a_summary(signum, tmp_path):
    proc = subprocess.Popen([executable('msm_graph'), '--ros-args', '-p',
                             'simulator:duration:=0.0'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, cwd=tmp_path)
    try:
        time.sleep(4.0)  # start-up and some lockstep steps
        assert proc.poll() is None
        proc.send_signal(signum)
        output, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, output
    assert 'msm_graph summary' in output and 'Traceback' not in output
    steps = int(output.split('msm_graph summary')[1].split(' steps')[0].rsplit(',', 1)[1])
    assert steps > 0


@pytest.fixture(scope='module')
def tanh_run(tmp_path_factory):
    """msm_graph for 150 s with the tanh Casimir: its folder, summary.json and bag.

    2kC' = 1 s·tanh((0.36 − L²)/0.12): + below |L| = 0.6, − above: the paper's body from
    L(0) = (1, .1, .1) (|L| = 1.01, H = 0.056 J, |L| ∈ [0.335, 1.058]) relaxes onto the
    torque-free polhode with |L| = 0.6 N·m·s at the same H; the hold projection keeps the
    sampled-data H drift at round-off.
    """
    folder = tmp_path_factory.mktemp('tanh')
    out, bag = folder / 'summary.json', folder / 'run.mcap'
    controller = ['casimir:=tanh', 'gain:=1.0', 'casimir_reference_momentum:=0.6',
                  'casimir_width:=0.1', 'energy_conserving_hold:=true', 'hold_period:=0.1',
                  'hold_step:=0.1']  # the hold matched to the simulator, from the first sample
    args = [arg for value in controller for arg in ('-p', f'msm_controller:{value}')]
    result = subprocess.run(
        [executable('msm_graph'), '--summary-json', str(out), '--bag', str(bag), '--ros-args',
         '-p', 'simulator:duration:=150.0', '-p', 'simulator:lockstep_timeout:=30.0', *args],
        capture_output=True, text=True, timeout=600, cwd=folder)  # no missed reply on a
    # loaded machine: a reply late by more than lockstep_timeout would step with zero torque
    assert result.returncode == 0, result.stdout + result.stderr
    return folder, json.loads(out.read_text()), bag


def _analyse(run, name: str, *extra: str) -> dict:
    """msm_analyze --replay on the tanh run's bag: its summary.json."""
    folder, _, bag = run
    done = subprocess.run(
        [executable('msm_analyze'), str(bag), '--no-plots', '--no-csv', '--replay', '-o',
         str(folder / name), *extra], capture_output=True, text=True, timeout=300,
        cwd=folder)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads((folder / name / 'summary.json').read_text())


@pytest.fixture(scope='module')
def tanh_report(tanh_run):
    """The analysis (and replay) of the tanh run with its recorded parameters."""
    return _analyse(tanh_run, 'analysis')


def test_tanh_graph_runs_every_step_with_no_missed_reply(tanh_run):
    _, summary, _ = tanh_run
    assert summary['steps'] == 1500 and summary['missed_replies'] == 0


def test_tanh_graph_ends_on_the_polhode_of_norm_0_6(tanh_run):
    _, summary, _ = tanh_run
    assert summary['target_axis'] is None  # no axis: a polhode
    assert abs(summary['momentum_norm'] - 0.6) < 1e-6 * 0.6
    angles = summary['axis_angles_deg']
    assert min(angles.values()) > 20.0  # on neither axis: a polhode around the major one


def test_tanh_graph_conserves_h_to_round_off(tanh_run):
    _, summary, _ = tanh_run
    assert abs(summary['relative_energy_drift']) < 1e-12


def test_tanh_analysis_finds_the_polhode_the_casimir_selects(tanh_report):
    assert tanh_report['casimir_form'] == 'tanh'
    assert tanh_report['selected_momentum_norm'] == 0.6
    assert tanh_report['selected_momentum_error'] < 1e-6
    assert [s['stability'] for s in tanh_report['selected_sets']] == [
        'repelling', 'attracting', 'repelling']


def test_tanh_analysis_finds_the_free_energy_monotone(tanh_report):
    drop = tanh_report['initial_free_energy'] - tanh_report['final_free_energy']
    assert drop > 0.0 and tanh_report['free_energy_rise'] < 1e-12 * drop  # to round-off


def test_tanh_replay_rebuilds_every_torque_bit_for_bit(tanh_report):
    # the replay rebuilds the Casimir from the recorded parameters
    assert tanh_report['replay']['matched'] >= 1500
    assert tanh_report['replay']['mismatches'] == 0


def test_tanh_replay_with_another_width_mismatches(tanh_run):
    other = _analyse(tanh_run, 'other', '--param', 'casimir_width=0.11')
    assert other['replay']['mismatches'] > 0  # the width is what the replay used


@pytest.mark.skipif(ahead_of_time() is None, reason='no ahead-of-time kernels (make kernels)')
def test_graph_steps_on_the_ahead_of_time_kernels_without_importing_numba(tmp_path):
    result = subprocess.run(
        [sys.executable, '-X', 'importtime', executable('msm_graph'), '--no-record',
         '--ros-args', '-p', 'simulator:duration:=2.0'], capture_output=True, text=True,
        timeout=300, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    imported = {line.rsplit('|', 1)[1].strip() for line in result.stderr.splitlines()
                if line.startswith('import time:')}
    assert 'msm_ros.physics.kernels' in imported and 'msm_ros.jit' in imported
    assert not {name for name in imported if name.split('.')[0] in ('numba', 'llvmlite')}
    assert 'msm_graph summary' in result.stdout
