# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The campaign runner: partitions, resume, the same bits on every backend and partitioning."""

from __future__ import annotations

import io
import math

import pytest

from msm_ros.campaign import runner
from msm_ros.campaign.runner import Backend, Progress, resolve_engine, run_campaign
from msm_ros.campaign.scalar import run_scalar
from msm_ros.campaign.schema import RESULT_FIELDS, Case
from msm_ros.errors import ConfigError

SHORT = Case(duration=6.0, gain=0.5)
#: One case per option the loop has, 6 s each (60 control periods at most).
CASES = [SHORT, Case(duration=6.0, gain=-0.3, control_period=0.2),
         Case(duration=6.0, gyro_noise_std=1e-3, seed=4),
         Case(duration=6.0, gyro_bias=(1e-3, 0.0, -1e-3), mounting_error=(0.02, 0.0, 0.01)),
         Case(duration=6.0, model_inertia=(11.0, 5.0, 1.2), torque_limit=1e-3),
         Case(duration=6.0, energy_conserving_hold=True, control_period=0.3),
         Case(duration=6.0, latency=0.2),
         Case(duration=6.0, actuation='magnetorquer', dipole_limit=30.0, control_period=0.5),
         Case(duration=6.0, initial_angular_momentum=(0.1, 0.1, 1.0), gain=1.0),
         Case(duration=6.0, inertia=(3.0, 2.0, 1.0), gyro_noise_std=1e-4, seed=9),
         Case(duration=6.0, gain=0.0)]


def same(a: list[dict[str, float]], b: list[dict[str, float]]) -> bool:
    """Equal bit for bit, NaN equal to NaN."""
    return [[repr(row[f]) for f in RESULT_FIELDS] for row in a] == \
        [[repr(row[f]) for f in RESULT_FIELDS] for row in b]


@pytest.fixture(scope='module')
def reference():
    return run_scalar(CASES)


@pytest.fixture(scope='module', params=runner.ENGINES)
def engine_reference(request):
    """(engine, its results of CASES in one call) for each engine (both are in the tree:
    an engine that cannot run CASES fails the tests, it is not skipped)."""
    return request.param, runner.engine(request.param)(CASES)


class SimulatedCrashError(Exception):
    pass


def test_interrupted_run_resumes_without_redoing_partitions(tmp_path, monkeypatch, reference):
    def interrupt(index: int) -> None:
        if index == 1:
            raise SimulatedCrashError

    with pytest.raises(SimulatedCrashError):
        run_campaign(CASES, tmp_path, digest='d1', partition_size=3, backend=Backend(jobs=1),
                     progress=False, on_partition=interrupt)
    assert sorted(p.name for p in (tmp_path / 'partitions').glob('*.csv')) == ['0.csv',
                                                                              '1.csv']
    calls: list[int] = []

    def counting(cases):
        calls.append(len(cases))
        return run_scalar(cases)

    monkeypatch.setattr(runner, 'run_scalar', counting)
    results = run_campaign(CASES, tmp_path, digest='d1', backend=Backend(jobs=1),
                           progress=False)  # the stored partition size is reused
    assert calls == [3, 2]  # partitions 2 and 3 only (cases 6–8 and 9–10)
    assert same(results, reference)
    calls.clear()
    assert same(run_campaign(CASES, tmp_path, digest='d1', backend=Backend(jobs=1),
                             progress=False), reference)
    assert calls == []  # all done: nothing recomputed


def test_another_spec_in_same_folder_errors_unless_overwrite(tmp_path, reference):
    run_campaign(CASES[:2], tmp_path, digest='first', partition_size=1,
                 backend=Backend(jobs=1), progress=False)
    with pytest.raises(ConfigError, match=r"holds another campaign .*spec_digest 'first' "
                       r"there, 'second' now.*--overwrite"):
        run_campaign(CASES[:2], tmp_path, digest='second', backend=Backend(jobs=1),
                     progress=False)
    with pytest.raises(ConfigError, match="partition_size 1 there, 2 now"):
        run_campaign(CASES[:2], tmp_path, digest='first', partition_size=2,
                     backend=Backend(jobs=1), progress=False)
    results = run_campaign(CASES[:3], tmp_path, digest='second', partition_size=2,
                           backend=Backend(jobs=1), progress=False, overwrite=True)
    assert same(results, reference[:3])
    assert sorted(p.name for p in (tmp_path / 'partitions').glob('*.csv')) == ['0.csv',
                                                                              '1.csv']


@pytest.mark.parametrize('size', [1, 7, len(CASES)])
def test_results_are_the_same_bits_for_every_partition_size(tmp_path, size, engine_reference):
    name, reference = engine_reference
    results = run_campaign(CASES, tmp_path, digest='p', engine_name=name, partition_size=size,
                           backend=Backend(jobs=1), progress=False)
    assert same(results, reference)


def test_local_pool_and_dask_cluster_give_the_inline_bits(tmp_path, engine_reference):
    pytest.importorskip('distributed')
    name, reference = engine_reference
    pool = run_campaign(CASES, tmp_path / 'pool', digest='p', engine_name=name,
                        partition_size=2, backend=Backend(jobs=2), progress=False)
    dask = run_campaign(CASES, tmp_path / 'dask', digest='p', engine_name=name,
                        partition_size=3, backend=Backend(dask_local=2), progress=False)
    assert same(pool, reference) and same(dask, reference)
    assert (tmp_path / 'dask' / 'partitions' / '3.csv').exists()


def test_reference_results_hold_every_field_and_option_effect(reference):
    assert all(set(row) == set(RESULT_FIELDS) for row in reference)
    plain, hold, magnetorquer, no_gain = reference[0], reference[5], reference[7], reference[10]
    assert math.isnan(plain['peak_dipole']) and magnetorquer['peak_dipole'] > 0.0
    assert magnetorquer['peak_dipole'] <= 30.0 * math.sqrt(3.0)
    assert abs(hold['relative_energy_drift']) < 1e-13 < abs(plain['relative_energy_drift'])
    assert reference[4]['peak_torque'] <= 1e-3 * (1 + 1e-12)
    assert math.isnan(no_gain['predicted_decay_rate']) and no_gain['aligned'] == 0.0
    assert [row['steps'] for row in reference[:2]] == [60.0, 30.0]


def test_progress_without_tqdm_prints_runs_done_and_an_eta(monkeypatch):
    real = runner.importlib.import_module

    def no_tqdm(name, *args):
        if name == 'tqdm':
            raise ImportError(name)
        return real(name, *args)

    monkeypatch.setattr(runner.importlib, 'import_module', no_tqdm)
    stream = io.StringIO()
    bar = Progress(10, 4, stream=stream, interval=0.0)
    bar.update(3)
    bar.update(3)
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith('msm_sweep: 4/10 runs') and 'ETA unknown' in lines[0]
    assert lines[1].startswith('msm_sweep: 7/10 runs') and 'ETA ' in lines[1]
    assert lines[-1].startswith('msm_sweep: 10/10 runs')


@pytest.fixture
def no_batch_engine(monkeypatch):
    """The batch engine's module cannot be imported (as without its extra)."""
    real = runner.importlib.import_module

    def no_batch(name, *args):
        if name == 'msm_ros.campaign.batch':
            raise ModuleNotFoundError(name, name=name)
        return real(name, *args)

    monkeypatch.setattr(runner.importlib, 'import_module', no_batch)


def test_a_missing_batch_engine_asked_for_is_a_clear_error(no_batch_engine):
    with pytest.raises(ConfigError, match=r'engine batch: .* use --engine scalar'):
        runner.engine('batch')


def test_without_the_batch_engine_the_default_warns_to_scalar(no_batch_engine):
    warning = io.StringIO()
    assert resolve_engine(None, warn=warning) == 'scalar'
    assert 'running the scalar engine' in warning.getvalue()


def test_an_unknown_engine_is_refused_naming_the_choices():
    with pytest.raises(ConfigError, match="engine: must be one of batch, scalar, got 'fast'"):
        runner.engine('fast')
