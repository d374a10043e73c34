# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Sampled-data energy drift against the hold interval h, with and without the option.

Paper case L(0) = (.1, .1, 1), 2kC' = +0.1, I = (10, 5, 1). For each h the relative drift
(H − H₀)/H₀ at the end of the run is measured

- through the real DDS graph (``msm_graph`` in lockstep, plant dt = min(h, 0.1) s, the
  controller's ``hold_step`` = dt), plain zero-order hold and ``energy_conserving_hold``;
- offline against a finer plant (dt = h/10) with the prediction step h_s = dt·10: the
  residual of the option against a body it does not model exactly, O(h_s⁴);
- offline with a transport latency d = h/2: plain, option unaware of d, option given d.

Usage: ``python benchmarks/energy_drift.py [--duration 100] [--no-graph] [--markdown F]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from msm_ros.apps.paper import CASES, PAPER_INERTIA, graph_params, run_graph
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import simulate_hold
from msm_ros.physics.rigid_body import InertiaTensor

PERIODS = (0.5, 0.1, 0.05, 0.01)


def _drift(plant) -> float:
    return (plant.energy - plant.initial_energy) / plant.initial_energy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=100.0)
    parser.add_argument('--no-graph', action='store_true')
    parser.add_argument('--markdown', type=Path, default=None)
    options = parser.parse_args()
    case = CASES[2]
    law = MetriplecticLaw(InertiaTensor.from_values(PAPER_INERTIA), case.gain)
    lines = [(f'Relative H drift after {options.duration:g} s, L(0) = {case.initial}, '
              f"2kC' = {case.gain:+g}:"), '',
             ('| h s | graph plain | graph energy-conserving | offline option, plant dt = h/10 '
              '| latency h/2 plain | latency h/2, option ignores d | latency h/2, option with d |'),
             '|---|---|---|---|---|---|---|']
    with tempfile.TemporaryDirectory() as scratch:
        for h in PERIODS:
            dt = min(h, 0.1)
            graph = ['—', '—']
            if not options.no_graph:
                for i, conserving in enumerate((False, True)):
                    summary = run_graph(graph_params(case, options.duration, h, dt, conserving),
                                        Path(scratch), f'h{h:g}_{conserving}')
                    graph[i] = f"{summary['relative_energy_drift']:+.2e}"
            fine, _ = simulate_hold(case.initial, law, options.duration, h, h / 10.0,
                                    energy_conserving=True, hold_step=dt)
            latency = [simulate_hold(case.initial, law, options.duration, h, dt,
                                     energy_conserving=conserving, latency=h / 2.0,
                                     compensate_latency=known)[0]
                       for conserving, known in ((False, False), (True, False), (True, True))]
            lines.append(f'| {h:g} | {graph[0]} | {graph[1]} | {_drift(fine):+.2e} | '
                         + ' | '.join(f'{_drift(p):+.2e}' for p in latency) + ' |')
            print(lines[-1], flush=True)
    text = '\n'.join(lines) + '\n'
    print(text)
    if options.markdown is not None:
        options.markdown.write_text(text)


if __name__ == '__main__':
    main()
