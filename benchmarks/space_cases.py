# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's six cases with magnetorquers: the circular dipole against an ISS-like TLE orbit in
IGRF-14, without and with the gravity gradient (docs/actuation.md's table).

Each case through the scalar campaign engine (the nodes' cores, lockstep pairing): 0.1 s
control period and plant step; time to 1° (settling), the final alignment and |H/H₀ − 1| at
the end. Prints a Markdown table and one RESULT line.

    python benchmarks/space_cases.py [--duration 3600] [--jobs 2]
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor

from harness import emit
from msm_ros.campaign.scalar import run_case
from msm_ros.campaign.schema import Case
from msm_ros.environment.orbit import ISS_LIKE_TLE

#: (figures, 2kC', L(0)) of the paper's six cases.
CASES = (('1–2', 0.1, (1.0, 0.1, 0.1)), ('3–4', 0.1, (0.1, 1.0, 0.1)),
         ('5–6', 0.1, (0.1, 0.1, 1.0)), ('7–8', -0.1, (1.0, 0.1, 0.1)),
         ('9–10', -0.1, (0.1, 1.0, 0.1)), ('11–12', -0.1, (0.1, 0.1, 1.0)))
#: environment name → the Case fields that set it.
ENVIRONMENTS = {'dipole': {},
                'igrf': {'orbit': 'tle', 'tle': ISS_LIKE_TLE, 'field_model': 'igrf'},
                'igrf+gg': {'orbit': 'tle', 'tle': ISS_LIKE_TLE, 'field_model': 'igrf',
                            'gravity_gradient': True}}


def one(job: tuple[str, float, tuple[float, float, float], str, float]) -> dict:
    figures, gain, momentum, environment, duration = job
    row = run_case(Case(gain=gain, initial_angular_momentum=momentum, duration=duration,
                        actuation='magnetorquer', **ENVIRONMENTS[environment]))
    return {'figures': figures, 'environment': environment, **row}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0)
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    jobs = [(f, g, m, e, args.duration) for f, g, m in CASES for e in ENVIRONMENTS]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    by = {(r['figures'], r['environment']): r for r in rows}
    names = list(ENVIRONMENTS)
    print('| fig | 2kC\' | L(0) | t(1°) s ' + ' / '.join(names) + ' | final angle ° '
          + ' / '.join(names) + ' | \\|H/H₀ − 1\\| at the end ' + ' / '.join(names) + ' |')
    print('|---|---|---|---|---|---|')
    for figures, gain, momentum in CASES:
        cells = [by[(figures, e)] for e in names]
        print(f'| {figures} | {gain:+g} | {momentum} | '
              + ' / '.join(_time(c['time_to_aligned']) for c in cells) + ' | '
              + ' / '.join(f"{c['final_alignment_deg']:.3g}" for c in cells) + ' | '
              + ' / '.join(f"{abs(c['relative_energy_drift']):.1e}" for c in cells) + ' |')
    emit('space_cases', rows=rows)


def _time(value: float) -> str:
    return 'never' if math.isnan(value) else f'{value:.1f}'


if __name__ == '__main__':
    main()
