# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's six cases (Figs 1–12: 2kC' = ±0.1 s, three L(0)) through the DDS graph, end to end.

Each case is one ``msm_graph`` process as a user runs it (config/msm.yaml: lockstep,
dt = control period = 0.1 s, 1500 s of sim time = 15,000 closed-loop steps through DDS,
with ``--record`` also written to an MCAP bag by the logger, msm_graph's default), on its own
ROS_DOMAIN_ID, ``--jobs`` at a time. The figure is the wall time from the first start to
the last exit, start-up and discovery included.

    python benchmarks/paper_cases.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from harness import BIN, emit

CASES = [(gain, momentum) for gain in (0.1, -0.1)
         for momentum in ((1.0, 0.1, 0.1), (0.1, 1.0, 0.1), (0.1, 0.1, 1.0))]


def run_case(index: int, gain: float, momentum: tuple, folder: Path, domain: int,
             recording: bool) -> dict:
    summary = folder / f'case{index}.json'
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    start = time.perf_counter()
    record = ['--bag', str(folder / f'case{index}.mcap')] if recording else ['--no-record']
    subprocess.run([str(BIN / 'msm_graph'), '--summary-json', str(summary), *record,
                    '--ros-args',
                    '--log-level', 'warn',
                    '-p', f'simulator:initial_angular_momentum:=[{",".join(map(str, momentum))}]',
                    '-p', f'msm_controller:gain:={gain}'],
                   env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=600)
    result = json.loads(summary.read_text())
    return {'gain': gain, 'initial_angular_momentum': list(momentum),
            'wall_s': time.perf_counter() - start, 'steps': result['steps'],
            'missed_replies': result['missed_replies'],
            'alignment_deg': result['alignment_deg'],
            'relative_energy_drift': result['relative_energy_drift']}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--jobs', type=int, default=2, help='cases run at the same time')
    parser.add_argument('--record', action='store_true', help='record each case to MCAP')
    args = parser.parse_args()
    base = random.SystemRandom().randint(120, 200)
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.jobs) as pool:
        start = time.perf_counter()
        futures = [pool.submit(run_case, i, gain, momentum, Path(tmp), (base + i) % 230 + 1,
                               args.record)
                   for i, (gain, momentum) in enumerate(CASES)]
        cases = [future.result() for future in futures]
        total = time.perf_counter() - start
    for case in cases:
        print(f'gain {case["gain"]:+.1f} L(0) {case["initial_angular_momentum"]}: '
              f'{case["steps"]} steps in {case["wall_s"]:.1f} s '
              f'({case["steps"] / case["wall_s"]:.0f} steps/s), alignment '
              f'{case["alignment_deg"]:.3f} deg, missed {case["missed_replies"]}')
    print(f'six paper cases end to end{" (recorded)" if args.record else ""}: {total:.1f} s '
          f'with {args.jobs} at a time '
          f'({sum(c["steps"] for c in cases)} lockstep steps)')
    emit('paper_cases', total_s=total, jobs=args.jobs, recorded=args.record, cases=cases)


if __name__ == '__main__':
    main()
