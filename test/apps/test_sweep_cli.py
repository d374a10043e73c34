# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``msm_sweep`` end to end on config/sweep_tiny.yaml, and its one-line errors."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest
import yaml

from msm_ros.apps.sweep import main
from msm_ros.campaign.outputs import COLUMNS, write_runs
from msm_ros.campaign.plots import draw_plots
from msm_ros.campaign.scalar import run_scalar
from msm_ros.campaign.spec import expand
from support.paths import REPO

TINY = REPO / 'config' / 'sweep_tiny.yaml'


@pytest.fixture(scope='module')
def tiny_run(tmp_path_factory):
    output = tmp_path_factory.mktemp('sweep') / 'tiny'
    result = subprocess.run([sys.executable, '-m', 'msm_ros.apps.sweep', str(TINY),
                             '--output', str(output), '--engine', 'scalar', '--jobs', '2'],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return output, result


def test_tiny_campaign_writes_a_row_per_run_summary_and_plots(tiny_run):
    output, result = tiny_run
    assert f'results in {output}' in result.stdout
    with (output / 'runs.csv').open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 16 and tuple(rows[0]) == COLUMNS
    assert {row['gain'] for row in rows} == {'0.5', '1.0'}
    assert {row['gyro_noise_std'] for row in rows} == {'0.0', '0.001'}
    summary = json.loads((output / 'summary.json').read_text())
    assert summary['all']['runs'] == 16
    assert [entry['runs'] for entry in summary['per_axis']['control_period']] == [8, 8]
    converged = sum(float(row['aligned']) for row in rows)
    assert summary['all']['converged'] == converged
    assert sorted(p.name for p in (output / 'plots').glob('*.png')) == [
        'convergence_vs_noise.png', 'energy_drift.png', 'peak_torque.png',
        'time_to_aligned.png']
    # the progress line, or tqdm's bar where tqdm is installed (bsk, the basilisk extra, brings it)
    assert 'msm_sweep: 16/16 runs' in result.stderr or '| 16/16 [' in result.stderr


def test_rerun_on_same_folder_computes_nothing_same_rows(tiny_run, capsys):
    output, _ = tiny_run
    before = {p.name: p.stat().st_mtime_ns for p in (output / 'partitions').glob('*.csv')}
    runs = (output / 'runs.csv').read_text()
    assert main([str(TINY), '--output', str(output), '--engine', 'scalar', '--no-plots']) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (output / 'partitions').glob('*.csv')}
    assert after == before and (output / 'runs.csv').read_text() == runs
    assert 'runs, ' not in capsys.readouterr().err  # no progress: nothing left to run


def test_a_bad_spec_exits_2_with_one_line_naming_the_key(tmp_path, capsys):
    spec = yaml.safe_load(TINY.read_text())
    spec['grid']['control_period'] = [0.1, -0.5]
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    assert main([str(path), '--output', str(tmp_path / 'out'), '--engine', 'scalar']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [('msm_sweep: grid.control_period (row 4): control_period = -0.5: must be '
                   'in [1e-06, 10.0], got -0.5 (simulator parameter control_period)')]
    assert not (tmp_path / 'out').exists()  # before any run starts


def test_another_spec_in_a_used_folder_exits_2_until_overwrite(tmp_path, capsys):
    first, second = tmp_path / 'a.yaml', tmp_path / 'b.yaml'
    first.write_text('base: {duration: 2.0}\ngrid: {gain: [0.1, 0.2]}\n')
    second.write_text('base: {duration: 2.0}\ngrid: {gain: [0.3]}\n')
    output = ['--output', str(tmp_path / 'out'), '--engine', 'scalar', '--jobs', '1']
    assert main([str(first), *output]) == 0
    assert main([str(second), *output]) == 2
    assert '--overwrite' in capsys.readouterr().err
    assert main([str(second), *output, '--overwrite']) == 0
    with (tmp_path / 'out' / 'runs.csv').open() as stream:
        assert [row['gain'] for row in csv.DictReader(stream)] == ['0.3']


def test_scheduler_and_dask_local_exclude_each_other():
    with pytest.raises(SystemExit) as exit_:
        main([str(TINY), '--scheduler', 'tcp://localhost:8786', '--dask-local', '2'])
    assert exit_.value.code == 2


def test_runs_parquet_holds_the_csv_table_with_pyarrow(tmp_path):
    parquet = pytest.importorskip('pyarrow.parquet')
    campaign = expand({'base': {'duration': 2.0},
                       'grid': {'model_inertia': [None, [11.0, 5.0, 1.0]]}})
    results = run_scalar(campaign.cases)
    written = write_runs(tmp_path, campaign.cases, results)
    assert [p.name for p in written] == ['runs.csv', 'runs.parquet']
    table = parquet.read_table(tmp_path / 'runs.parquet').to_pydict()
    assert tuple(table) == COLUMNS
    assert table['model_inertia_1'] == [None, 11.0]
    assert table['final_L1'] == [r['final_L1'] for r in results]


def test_only_the_plots_the_axes_allow_are_drawn(tmp_path):
    campaign = expand({'base': {'duration': 2.0, 'control_period': 0.5, 'dt': 0.5},
                       'grid': {'gyro_noise_std': [0.0, 1e-3],
                                'actuation': ['wrench', 'magnetorquer']}})
    drawn = draw_plots(campaign, run_scalar(campaign.cases), tmp_path / 'noise')
    assert sorted(p.name for p in drawn) == ['convergence_vs_noise.png', 'peak_dipole.png',
                                             'peak_torque.png']
    single = expand({'base': {'duration': 2.0}})
    assert draw_plots(single, run_scalar(single.cases), tmp_path / 'single') == []
