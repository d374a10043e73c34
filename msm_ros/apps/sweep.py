# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``msm_sweep SPEC.yaml``: a design campaign of closed-loop runs (docs/campaigns.md).

Expands the SPEC (:mod:`msm_ros.campaign.spec`; a bad one stops here with one line naming
the key, exit status 2), runs the cases in partitions on a local process pool or Dask
(:mod:`msm_ros.campaign.runner`; an interrupted run resumes in the same ``--output``), then
writes runs.csv (runs.parquet with pyarrow), summary.json and the plots
(:mod:`msm_ros.campaign.outputs`, :mod:`msm_ros.campaign.plots`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from msm_ros.campaign.outputs import summarize_runs, write_runs, write_summary
from msm_ros.campaign.plots import draw_plots
from msm_ros.campaign.runner import ENGINES, Backend, resolve_engine, run_campaign
from msm_ros.campaign.spec import load_spec
from msm_ros.errors import ConfigError

__all__ = ['main', 'parser']


def parser() -> argparse.ArgumentParser:
    """The command line of ``msm_sweep``."""
    p = argparse.ArgumentParser(prog='msm_sweep', description=__doc__.split('\n')[0])
    p.add_argument('spec', type=Path, help='the campaign SPEC (YAML)')
    p.add_argument('--output', type=Path, default=None,
                   help='results folder (default: output/sweep/<SPEC name>)')
    p.add_argument('--jobs', type=int, default=0,
                   help='local worker processes (default: one per CPU; 1 = this process)')
    dask = p.add_mutually_exclusive_group()
    dask.add_argument('--scheduler', metavar='ADDRESS',
                      help='run on this Dask distributed scheduler (tcp://host:8786)')
    dask.add_argument('--dask-local', type=int, default=0, metavar='N',
                      help='start a Dask LocalCluster of N workers for the run')
    p.add_argument('--partition-size', type=int, default=None, metavar='P',
                   help='runs per partition (default: batch one per worker, scalar about 4 '
                   'per worker; a resumed run keeps its own)')
    p.add_argument('--engine', choices=ENGINES, default=None,
                   help='batch (vectorized, the default) or scalar (the nodes\' core, one '
                   'body at a time)')
    p.add_argument('--overwrite', action='store_true',
                   help='replace another campaign found in --output')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.add_argument('--no-plots', action='store_true', help='no plots')
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``msm_sweep``; returns the exit status."""
    options = parser().parse_args(argv)
    try:
        if options.jobs < 0:
            raise ConfigError(f'--jobs: must be >= 0, got {options.jobs}')
        if options.dask_local < 0:
            raise ConfigError(f'--dask-local: must be >= 1, got {options.dask_local}')
        campaign = load_spec(options.spec)
        output = options.output or Path('output') / 'sweep' / options.spec.stem
        engine = resolve_engine(options.engine)
        print(f'msm_sweep: {len(campaign.cases)} runs from {options.spec} '
              f'(engine {engine}) into {output}', flush=True)
        if campaign.unphysical_rows:
            print(f'msm_sweep: {len(campaign.unphysical_rows)} rows have an inertia no rigid '
                  'body has (I_max > I_mid + I_min, as the paper\'s σ = (10, 5, 1)); '
                  '"unphysical_inertia: refuse" in the SPEC refuses them', file=sys.stderr)
        results = run_campaign(
            campaign.cases, output, digest=campaign.digest, engine_name=engine,
            partition_size=options.partition_size,
            backend=Backend(jobs=options.jobs, scheduler=options.scheduler,
                            dask_local=options.dask_local),
            overwrite=options.overwrite, progress=not options.no_progress)
    except ConfigError as err:
        print(f'msm_sweep: {err}', file=sys.stderr)
        return 2
    files = write_runs(output, campaign.cases, results)
    summary = summarize_runs(campaign, results)
    files.append(write_summary(output, summary))
    if not options.no_plots:
        files += draw_plots(campaign, results, output / 'plots')
    overall = summary['all']
    print(f"msm_sweep: {overall['converged']}/{overall['runs']} runs aligned within "
          f"{summary['aligned_deg']:g}°; results in {output}:", flush=True)
    for path in files:
        print(f'  {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
