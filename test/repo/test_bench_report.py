# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""`make bench`'s report (benchmarks/run_all.py): targets judged like for like, honestly, and
the table written between the page's markers only. No benchmark is run here."""

from __future__ import annotations

import json
import sys

import pytest

from support.paths import REPO

sys.path.insert(0, str(REPO / 'benchmarks'))
import run_all


def _pingpong(lockstep_two: float, raw_two: float, graph: float, raw_one: float) -> dict:
    """A pingpong.py result with the given rates and CPU per exchange = 1e6 / rate."""
    def steps(rate):
        return {'steps_per_s': rate, 'cpu_us_per_step': 1e6 / rate}

    def trips(rate):
        return {'round_trips_per_s': rate, 'cpu_us_per_trip': 1e6 / rate}
    return {'lockstep_two_process': steps(lockstep_two), 'raw_two_process': trips(raw_two),
            'lockstep_graph': steps(graph), 'raw_one_process': trips(raw_one),
            'ratio_two_process': lockstep_two / raw_two, 'ratio_graph': graph / raw_one,
            'ratio_graph_vs_raw_two_process': graph / raw_two}


def _row(text: str, metric: str) -> list[str]:
    line = next(line for line in text.splitlines() if line.startswith(f'| {metric}'))
    return [cell.strip() for cell in line.strip('|').split('|')]


def test_lockstep_target_is_judged_on_its_own_layout_ping_pong():
    # msm_graph at 2× the two-process ping-pong but 0.5× the one-process one: not met
    text = run_all.table({'pingpong': [_pingpong(2950.0, 3000.0, 6000.0, 12000.0)]}, 'cap')
    two = _row(text, 'lockstep steps/s, msm_simulator + msm_controller (2 proc)')
    one = _row(text, 'lockstep steps/s, msm_graph (1 proc)')
    assert (two[3], two[4], two[-1]) == ('3000', '0.983', 'yes')
    assert (one[3], one[4], one[-1]) == ('12000', '0.5', 'no')
    informative = _row(text, '  msm_graph against the raw ping-pong across 2 proc')
    assert (informative[4], informative[-2], informative[-1]) == ('2', '', '')


def test_missed_target_gets_a_note_with_the_same_run_cpu():
    text = run_all.table({'pingpong': [_pingpong(2000.0, 4000.0, 11000.0, 12000.0)]}, 'cap')
    notes = [line for line in text.splitlines() if line.startswith('- **')]
    assert len(notes) == 1
    assert 'msm_simulator + msm_controller (2 proc): no' in notes[0]
    assert '500 µs of CPU (both sides) against 250 µs per raw round trip' in notes[0]


def test_controller_cpu_is_judged_against_same_run_echo():
    def latency(controller: float, raw: float) -> dict:
        rows = [{'rate_hz': 1000.0, 'target': t, 'cpu_core_fraction': c, 'p50_ms': 0.3,
                 'p99_ms': 1.0} for t, c in (('raw', raw), ('controller', controller))]
        return {'rows': rows, 'controller_1000hz_cpu_ratio': controller / raw,
                'controller_1000hz_p99_ratio': 1.0}
    metric = 'controller CPU at 1000 Hz IMU'
    # 24 % of a core would have met an absolute 25 %; against an echo at 20 % it is 1.2×
    assert _row(run_all.table({'latency': [latency(0.24, 0.20)]}, ''), metric)[-1] == 'no'
    assert _row(run_all.table({'latency': [latency(0.21, 0.20)]}, ''), metric)[-1] == 'yes'


def test_a_target_whose_figure_is_missing_reads_not_measured():
    result = _pingpong(2950.0, 3000.0, 6000.0, 12000.0)
    del result['ratio_graph']
    text = run_all.table({'pingpong': [result]}, '')
    assert _row(text, 'lockstep steps/s, msm_graph (1 proc)')[-1] == 'no (not measured)'


def test_the_table_replaces_only_what_stands_between_the_markers(tmp_path):
    page = tmp_path / 'performance.md'
    page.write_text(f'# Title\n\nprose above\n\n{run_all.BEGIN}\nold table\n{run_all.END}\n\n'
                    'prose below\n')
    run_all.write_section(page, 'new table')
    run_all.write_section(page, 'newer table')
    assert page.read_text() == (f'# Title\n\nprose above\n\n{run_all.BEGIN}\nnewer table\n'
                                f'{run_all.END}\n\nprose below\n')


def test_a_page_without_markers_is_left_alone_and_named(tmp_path):
    page = tmp_path / 'performance.md'
    page.write_text('only prose\n')
    with pytest.raises(SystemExit, match=r'performance\.md: no <!-- bench:begin -->'):
        run_all.write_section(page, 'table')
    assert page.read_text() == 'only prose\n'


def test_the_project_page_has_the_markers():
    assert run_all.BEGIN in run_all.PAGE.read_text() and run_all.END in run_all.PAGE.read_text()


def test_note_splits_the_step_into_ping_pong_and_node_work():
    result = _pingpong(2000.0, 4000.0, 11000.0, 12000.0)
    result['wire_two_process'] = {'round_trips_per_s': 10000.0, 'cpu_us_per_trip': 100.0}
    text = run_all.table({'pingpong': [result]}, 'cap')
    [note] = [line for line in text.splitlines() if line.startswith('- **')]
    # 500 µs per step, 250 µs per raw trip, 100 µs per trip on bytes
    assert "the ping-pong on bytes costs 100 µs: the nodes' own work per step" in note
    assert '≈ 400 µs, against the ≈ 150 µs that the raw ping-pong spends' in note


def test_load_with_only_reruns_those_keeping_other_rows(tmp_path, monkeypatch):
    saved = tmp_path / 'results.json'
    old = {'energy_audit': {'free_energy_error_J': 1e-15, 'audit_residual_J': 2e-15,
                            'us_per_step': 31.0},
           'gauss_legendre': {}, 'dop853': {'evaluations': 1}, 'evaluation_ratio': {}}
    saved.write_text(json.dumps({'caption': 'the old run.', 'results': {
        'integrator': [old], 'pingpong': [_pingpong(1.0, 1.0, 1.0, 1.0)]}}))
    page = tmp_path / 'performance.md'
    page.write_text(f'prose\n{run_all.BEGIN}\nold table\n{run_all.END}\n')
    ran = []

    def fake_run(script, *args):
        ran.append(script)
        return _pingpong(2950.0, 3000.0, 6000.0, 12000.0)
    monkeypatch.setattr(run_all, 'run', fake_run)
    monkeypatch.setattr(sys, 'argv', ['run_all.py', '--load', str(saved), '--only', 'pingpong',
                                      '--repeats', '1', '--page', str(page), '--save',
                                      str(saved)])
    run_all.main()
    assert ran == ['pingpong.py']
    sources = json.loads(saved.read_text())['sources']
    assert sources['integrator'] == 'the old run.' and '--only pingpong' in sources['pingpong']
    text = page.read_text()
    assert _row(text, 'lockstep steps/s, msm_simulator + msm_controller (2 proc)')[1] == '2950'
    assert _row(text, '  closed-loop plant step (advance + torque law)')[1] == '31'
    assert '--only pingpong --repeats 1`' in text and 'The rows of integrator: the old run.' in text
    assert 'The rows of pingpong: Measured on' in text  # this run's rows are named too


def test_quick_plan_runs_each_benchmark_with_a_target_once():
    targeted = {spec['key'] for spec in run_all.ROWS if spec['meets'] is not None}
    steps = run_all.plan(quick=True)
    assert {key for key, *_ in steps} == targeted
    assert all(count == 1 for *_, count in steps)
    assert all(args == run_all.QUICK.get(key, run_all.SUITE[key][1])
               for key, _, args, _ in steps)


def test_quick_plan_with_only_keeps_an_untargeted_benchmark():
    assert run_all.plan(quick=True, only=['wire_codec', 'load']) == [
        ('wire_codec', 'wire_codec.py', (), 1), ('load', 'load.py', run_all.QUICK['load'], 1)]


def test_full_plan_is_the_suite_with_its_repeats():
    assert [(key, count) for key, _, _, count in run_all.plan(quick=False)] == [
        (key, repeats) for key, (_, _, repeats) in run_all.SUITE.items()]
    assert {count for *_, count in run_all.plan(quick=False, repeats=5)} == {5}


def test_progress_line_gives_position_and_minutes_left():
    assert run_all.progress(3, 21, 'pingpong', 360.0) == '[3/21] pingpong … ETA 6 min'
    assert run_all.progress(1, 2, 'load', 42.4) == '[1/2] load … ETA 42 s'


def test_eta_stretches_what_is_left_by_the_overrun_so_far_only():
    assert run_all.eta_s(100.0, 0.0, 0.0) == 100.0
    assert run_all.eta_s(100.0, 50.0, 100.0) == 200.0  # twice as slow as expected so far
    assert run_all.eta_s(100.0, 50.0, 10.0) == 100.0  # faster: fixed-time runs stay fixed


def test_expected_duration_prefers_the_saved_measurement():
    saved = {'full': {'load': 12.0}}
    assert run_all.expected_s('load', False, saved) == 12.0
    assert run_all.expected_s('load', True, saved) == run_all.EXPECTED_S['load'][1]
    assert run_all.expected_s('not_a_benchmark', False, {}) == run_all.DEFAULT_S


def test_run_plan_prints_progress_and_records_durations(monkeypatch, capsys):
    monkeypatch.setattr(run_all, 'run', lambda script, *args: {'script': script})
    results, durations = {}, {'full': {'pingpong': 600.0, 'latency': 600.0}}
    steps = run_all.plan(quick=False, only=['pingpong', 'latency'], repeats=2)
    assert run_all.run_plan(steps, results, durations, quick=False) == ['pingpong', 'latency']
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith('[1/2] pingpong: pingpong.py --executor events × 2 … ETA 40 min')
    assert lines[1].startswith('[2/2] latency: latency.py --seconds 3 × 2 … ETA ')
    assert results == {'pingpong': [{'script': 'pingpong.py'}] * 2,
                       'latency': [{'script': 'latency.py'}] * 2}
    assert durations['full']['pingpong'] < 60.0  # this run's seconds replace the saved ones


def _peers(absent: str | None = None) -> dict:
    figures = {'L_error': 1e-9, 'H_error': 1e-10, 'free_H_drift': 1e-15,
               'body_steps_per_s': 1e4}
    engines = {key: dict(figures) for key in ('scalar', 'batch', 'mujoco_0.1', 'mujoco_0.01',
                                                'mujoco_0.01_world', 'basilisk')}
    if absent:
        engines.update({key: {'absent': f'{absent} is not installed'} for key in engines
                        if key.startswith(absent)})
    return {'engines': engines}


def test_peer_rows_are_judged_against_run_case_of_the_same_run():
    result = _peers()
    result['engines']['mujoco_0.1']['body_steps_per_s'] = 5e4
    row = _row(run_all.table({'peers': [result]}, ''),
               'the MSM loop on MuJoCo RK4, dt 0.1 s: body-steps/s')
    assert row[1:5] == ['50000', '', '10000', '5']


def test_rows_of_an_absent_peer_are_skipped_with_the_reason():
    text = run_all.table({'peers': [_peers(absent='mujoco')]}, '')
    assert 'MuJoCo RK4' not in text.split('Rows skipped:')[0]
    assert _row(text, 'the MSM loop on Basilisk RK4, dt 0.1 s: body-steps/s')[1] == '10000'
    [skipped] = [line for line in text.splitlines() if 'is not installed' in line]
    assert skipped.startswith('- 7 rows from "the MSM loop on MuJoCo RK4, dt 0.1 s')
    assert skipped.endswith(': mujoco is not installed.')


def test_peers_table_goes_into_its_own_section_only(tmp_path):
    import peers
    page = tmp_path / 'performance.md'
    page.write_text(f'{run_all.BEGIN}\nmain\n{run_all.END}\n{peers.MARKERS[0]}\nold\n'
                    f'{peers.MARKERS[1]}\n')
    result = {'periods': 20, 'bodies': 2, 'repeats': 1, **_peers(absent='basilisk')}
    run_all.write_peers(page, result)
    text = page.read_text()
    assert '\nmain\n' in text and '\nold\n' not in text
    assert '| MuJoCo RK4, dt 0.1 s | 1.0e-09 | 1.0e-10 | 1.0e-15 | 1e+04 |' in text
    assert '| absent: basilisk is not installed |' in text
    bare = tmp_path / 'bare.md'
    bare.write_text('no peers section\n')
    run_all.write_peers(bare, result)
    assert bare.read_text() == 'no peers section\n'
