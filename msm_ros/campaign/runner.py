# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Running a campaign: fixed partitions, a local process pool or Dask, resumable.

:func:`run_campaign` cuts the cases into partitions of P (partition i = cases [i·P, (i+1)·P)),
each one call of the engine (:func:`engine`: ``batch`` or ``scalar``) in this process, a local
process pool or a Dask cluster; every run depends on its case alone, so the results are the same
bits whatever P, backend and worker count. Finished partitions are written atomically and a
rerun computes only the missing ones. Details: docs/campaigns.md (Outputs, Scale-out: Dask).
"""

from __future__ import annotations

import importlib
import json
import math
import os
import shutil
import sys
import time
from collections.abc import Callable, Generator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from msm_ros.campaign.outputs import csv_text, read_results, write_atomic
from msm_ros.campaign.scalar import run_scalar
from msm_ros.campaign.schema import Case
from msm_ros.errors import ConfigError

__all__ = ['ENGINES', 'DEFAULT_ENGINE', 'Engine', 'engine', 'resolve_engine', 'run_partition',
           'Backend', 'Progress', 'run_campaign', 'default_partition_size', 'MANIFEST']

Engine = Callable[[Sequence[Case]], list[dict[str, float]]]
ENGINES = ('batch', 'scalar')
#: The engine when none is named: batch, the vectorized one (scalar when it is missing).
DEFAULT_ENGINE = 'batch'
#: The file of ``<output>`` that says which campaign the partitions belong to.
MANIFEST = 'campaign.json'
_MANIFEST_KEYS = ('spec_digest', 'cases', 'partition_size', 'engine')


def engine(name: str) -> Engine:
    """The runner function of engine ``name`` (imported lazily: it runs in workers too).

    Raises:
        ConfigError: an unknown name, or ``batch`` while msm_ros.campaign.batch is missing.
    """
    if name == 'scalar':
        return run_scalar
    if name == 'batch':
        try:
            module = importlib.import_module('msm_ros.campaign.batch')
        except ModuleNotFoundError as err:
            if err.name != 'msm_ros.campaign.batch':
                raise
            raise ConfigError('engine batch: msm_ros.campaign.batch is not in this '
                              'installation; use --engine scalar') from err
        run: Engine = module.run_batch
        return run
    raise ConfigError(f'engine: must be one of {", ".join(ENGINES)}, got {name!r}')


def resolve_engine(name: str | None, *, warn: TextIO | None = sys.stderr) -> str:
    """The engine to run: ``name``, else the default one when importable.

    ``name``, or for None the :data:`DEFAULT_ENGINE` when importable, else ``scalar`` (said on
    ``warn``).
    """
    if name is not None:
        engine(name)
        return name
    try:
        engine(DEFAULT_ENGINE)
    except ConfigError as err:
        if warn is not None:
            print(f'msm_sweep: {err}; running the scalar engine', file=warn)
        return 'scalar'
    return DEFAULT_ENGINE


def run_partition(engine_name: str, cases: Sequence[Case]) -> list[dict[str, float]]:
    """One partition through engine ``engine_name`` (what a worker runs)."""
    results = engine(engine_name)(cases)
    if len(results) != len(cases):
        raise RuntimeError(f'engine {engine_name} returned {len(results)} results for '
                           f'{len(cases)} cases')
    return results


def default_partition_size(count: int, workers: int, engine_name: str = 'scalar') -> int:
    """The partition size P when none is given.

    ``batch``: one partition per worker, at most 10⁴ runs (the vectorized loop pays per
    step, not per body: large batches are what make it fast); ``scalar``: about four per
    worker (load balance, a finer progress bar), at most 1000.
    """
    workers = max(1, workers)
    if engine_name == 'batch':
        return max(1, min(10_000, math.ceil(count / workers)))
    return max(1, min(1000, math.ceil(count / (4 * workers))))


@dataclass(frozen=True)
class Backend:
    """Where partitions run.

    ``jobs`` local processes (1 = this process), or Dask: ``scheduler`` (an address) or
    ``dask_local`` (a LocalCluster of that many workers).
    """

    jobs: int = 0  # 0: os.cpu_count()
    scheduler: str | None = None
    dask_local: int = 0

    @property
    def workers(self) -> int:
        """The number of processes or Dask workers."""
        if self.dask_local:
            return self.dask_local
        return self.jobs or os.cpu_count() or 1

    @property
    def dask(self) -> bool:
        """Whether the partitions run on Dask."""
        return self.scheduler is not None or self.dask_local > 0


class Progress:
    """Runs done out of ``total``, with the ETA from this session's pace, on stderr."""

    def __init__(self, total: int, done: int, *, enabled: bool = True,
                 stream: TextIO = sys.stderr, interval: float = 1.0) -> None:
        self.total, self.done, self.enabled, self.stream = total, done, enabled, stream
        self.interval = interval
        self._start_done, self._start = done, time.monotonic()
        self._last = -math.inf
        self._bar: Any = None
        if enabled:
            try:
                tqdm = importlib.import_module('tqdm')
            except ImportError:
                self._line(force=True)
            else:
                self._bar = tqdm.tqdm(total=total, initial=done, unit='run', file=stream,
                                      desc='msm_sweep', smoothing=0.1)

    def update(self, runs: int) -> None:
        """Count ``runs`` more finished runs."""
        self.done += runs
        if self._bar is not None:
            self._bar.update(runs)
        elif self.enabled:
            self._line(force=self.done >= self.total)

    def _line(self, *, force: bool) -> None:
        now = time.monotonic()
        if not force and now - self._last < self.interval:
            return
        self._last = now
        elapsed, new = now - self._start, self.done - self._start_done
        eta = (f'ETA {elapsed / new * (self.total - self.done):.0f} s' if new
               else 'ETA unknown')
        print(f'msm_sweep: {self.done}/{self.total} runs, {elapsed:.0f} s, {eta}',
              file=self.stream, flush=True)

    def close(self) -> None:
        """Close the progress bar, if any."""
        if self._bar is not None:
            self._bar.close()


def _manifest(output: Path, wanted: dict[str, Any], *, overwrite: bool,
              explicit_size: bool) -> dict[str, Any]:
    """Check or write ``<output>/campaign.json``; the manifest in force."""
    path = output / MANIFEST
    if path.exists() and not overwrite:
        try:
            stored = json.loads(path.read_text())
        except ValueError as err:
            raise ConfigError(f'{path}: not a campaign manifest ({err}); use --overwrite') \
                from err
        if not explicit_size:
            wanted = {**wanted, 'partition_size': stored.get('partition_size')}
        different = [key for key in _MANIFEST_KEYS if stored.get(key) != wanted[key]]
        if different:
            raise ConfigError(
                f'--output {output}: holds another campaign ('
                + ', '.join(f'{key} {stored.get(key)!r} there, {wanted[key]!r} now'
                            for key in different)
                + '); use --overwrite to replace it, or another --output')
        return wanted
    for stale in ('partitions', 'runs.csv', 'runs.parquet', 'summary.json', 'plots'):
        target = output / stale
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
    text = json.dumps(wanted, indent=2) + '\n'
    write_atomic(path, lambda p: p.write_text(text))
    return wanted


def _completed_local(pending: dict[int, Sequence[Case]], engine_name: str, jobs: int
                     ) -> Generator[tuple[int, list[dict[str, float]]], None, None]:
    if jobs == 1:
        for index, cases in pending.items():
            yield index, run_partition(engine_name, cases)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures: dict[Future[list[dict[str, float]]], int] = {
            pool.submit(run_partition, engine_name, cases): index
            for index, cases in pending.items()}
        try:
            while futures:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in done:
                    yield futures.pop(future), future.result()
        finally:
            for future in futures:
                future.cancel()


def _completed_dask(pending: dict[int, Sequence[Case]], engine_name: str, backend: Backend,
                    tag: str) -> Generator[tuple[int, list[dict[str, float]]], None, None]:
    try:
        distributed = importlib.import_module('distributed')
    except ImportError as err:
        raise ConfigError('--scheduler/--dask-local need Dask distributed: pip install '
                          "'msm_ros[campaign]' (or 'dask[distributed]')") from err
    cluster = None
    if backend.scheduler is None:
        cluster = distributed.LocalCluster(n_workers=backend.dask_local, threads_per_worker=1,
                                           processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
    else:
        client = distributed.Client(backend.scheduler)
    try:
        futures = {client.submit(run_partition, engine_name, list(cases), pure=False,
                                 key=f'msm_sweep-{tag}-{index}'): index
                   for index, cases in pending.items()}
        for future in distributed.as_completed(list(futures)):
            yield futures[future], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _write_text(path: Path, text: str) -> None:
    write_atomic(path, lambda temporary: temporary.write_text(text))


def run_campaign(cases: Sequence[Case], output: Path, *, digest: str,
                 engine_name: str = 'scalar', partition_size: int | None = None,
                 backend: Backend = Backend(), overwrite: bool = False,
                 progress: bool = True,
                 on_partition: Callable[[int], None] | None = None
                 ) -> list[dict[str, float]]:
    """Run (or resume) the campaign of ``cases`` into ``output``; the results in case order.

    ``digest`` identifies the SPEC (:func:`~.spec.spec_digest`). ``on_partition(i)`` is
    called after partition i is written (what a test uses to interrupt a run).

    Raises:
        ConfigError: ``output`` holds another campaign, or a backend is not installed.
    """
    engine(engine_name)  # a missing engine fails before anything is written
    if partition_size is not None and partition_size < 1:
        raise ConfigError(f'--partition-size: must be >= 1, got {partition_size}')
    output.mkdir(parents=True, exist_ok=True)
    size = partition_size or default_partition_size(len(cases), backend.workers, engine_name)
    manifest = _manifest(output, {'spec_digest': digest, 'cases': len(cases),
                                  'partition_size': size, 'engine': engine_name},
                         overwrite=overwrite, explicit_size=partition_size is not None)
    size = int(manifest['partition_size'])
    folder = output / 'partitions'
    folder.mkdir(exist_ok=True)
    count = math.ceil(len(cases) / size)
    parts = {i: cases[i * size:(i + 1) * size] for i in range(count)}
    pending = {i: part for i, part in parts.items() if not (folder / f'{i}.csv').exists()}
    bar = Progress(len(cases), len(cases) - sum(map(len, pending.values())),
                   enabled=progress and bool(pending))
    tag = f'{digest[:12]}-{engine_name}-{size}'  # the task keys: one campaign's partitions
    completed = (_completed_dask(pending, engine_name, backend, tag) if backend.dask
                 else _completed_local(pending, engine_name, backend.workers))
    try:
        for index, results in completed:
            _write_text(folder / f'{index}.csv', csv_text(parts[index], results))
            bar.update(len(results))
            if on_partition is not None:
                on_partition(index)
    finally:
        completed.close()  # an interrupted run: cancel what is queued, stop the workers
        bar.close()
    return [row for i in range(count) for row in read_results(folder / f'{i}.csv')]
