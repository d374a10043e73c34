"""msm_graph: runs the whole loop in one process, stops cleanly, prints the summary."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import time

import pytest

from conftest import executable

pytestmark = pytest.mark.dds


def test_graph_runs_the_paper_scenario_to_its_duration_and_writes_the_summary(tmp_path):
    out = tmp_path / 'summary.json'
    result = subprocess.run(
        [executable('msm_graph'), '--summary-json', str(out), '--ros-args',
         '-p', 'simulator:duration:=100.0'], capture_output=True, text=True, timeout=300,
        cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'msm_graph summary' in result.stdout
    assert 'target L(1) (major, I = 10 kg·m²)' in result.stdout
    summary = json.loads(out.read_text())
    assert summary['time'] == 100.0 and summary['steps'] == 1000
    assert summary['missed_replies'] == 0
    assert summary['target_axis'] == 'L(1)'  # gain +0.1 from config/msm.yaml: the major axis
    assert list(summary['principal_moments'].items()) == [('L(1)', 10.0), ('L(2)', 5.0),
                                                          ('L(3)', 1.0)]
    # |L| grows monotonically towards √(2H·I₁) (the Casimir is the Lyapunov function; the
    # angle itself oscillates with the precession): from L(0) = (1, .1, .1) the gap shrinks
    gap0 = math.sqrt(2.0 * 0.056 * 10.0) - math.sqrt(1.02)
    gap = summary['target_momentum_norm'] - summary['momentum_norm']
    assert 0.0 < gap < 0.8 * gap0


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_graph_stops_on_a_signal_with_exit_code_zero_and_a_summary(signum, tmp_path):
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
