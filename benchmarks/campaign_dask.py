# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Dask LocalCluster overhead against the local process pool, for the same campaign.

One campaign (config/sweep_tiny.yaml's axes, ``--duration`` s per run, ``--samples`` L(0)
draws: 8 × samples runs) is run by msm_ros.campaign.runner.run_campaign into a fresh
folder each time: in this process (``jobs`` 1), on the local pool of ``--workers``
processes, and on a Dask LocalCluster of ``--workers`` workers (started by the run, as
``msm_sweep --dask-local N`` does; its start-up is timed separately too). The figures are
wall seconds (median of ``--repeats``, pool and Dask alternating) and their ratio; the
results of the three are checked equal bit for bit.

    python benchmarks/campaign_dask.py [--engine scalar|batch] [--workers 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import tempfile
import time
from pathlib import Path

from harness import REPO, emit
from msm_ros.campaign.runner import Backend, resolve_engine, run_campaign
from msm_ros.campaign.spec import expand, load_spec


def timed(cases, folder: Path, engine: str, size: int, backend: Backend) -> tuple[float, list]:
    start = time.perf_counter()
    results = run_campaign(cases, folder, digest='bench', engine_name=engine,
                           partition_size=size, backend=backend, progress=False)
    return time.perf_counter() - start, results


def cluster_start(workers: int) -> float:
    distributed = importlib.import_module('distributed')
    start = time.perf_counter()
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    client.wait_for_workers(workers)
    elapsed = time.perf_counter() - start
    client.close()
    cluster.close()
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--engine', choices=('batch', 'scalar'), default=None)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--samples', type=int, default=8, help='L(0) draws (8 runs each)')
    parser.add_argument('--duration', type=float, default=300.0, help='s per run')
    parser.add_argument('--repeats', type=int, default=3)
    options = parser.parse_args()
    engine = resolve_engine(options.engine)
    spec = dict(load_spec(REPO / 'config' / 'sweep_tiny.yaml').spec)
    spec['samples'] = options.samples
    spec['base'] = {**spec['base'], 'duration': options.duration}
    cases = expand(spec).cases
    size = max(1, len(cases) // (4 * options.workers))
    steps = sum(round(c.duration / c.control_period) for c in cases)
    pools, dasks = [], []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        inline_s, inline = timed(cases, folder / 'inline', engine, size, Backend(jobs=1))
        for i in range(options.repeats):
            seconds, pool = timed(cases, folder / f'pool{i}', engine, size,
                                  Backend(jobs=options.workers))
            pools.append(seconds)
            seconds, dask = timed(cases, folder / f'dask{i}', engine, size,
                                  Backend(dask_local=options.workers))
            dasks.append(seconds)
    start_s = cluster_start(options.workers)
    pool_s, dask_s = statistics.median(pools), statistics.median(dasks)
    same = [repr(r) for r in inline] == [repr(r) for r in pool] == [repr(r) for r in dask]
    emit('campaign_dask', engine=engine, runs=len(cases), body_steps=steps,
         partition_size=size, workers=options.workers, inline_s=inline_s, pool_s=pool_s,
         dask_local_s=dask_s, dask_cluster_start_s=start_s,
         dask_over_pool=dask_s / pool_s, dask_overhead_s=dask_s - pool_s,
         pool_speedup_over_inline=inline_s / pool_s, identical_results=same,
         pool_runs_s=pools, dask_runs_s=dasks)


if __name__ == '__main__':
    main()
