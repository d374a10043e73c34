# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The field's cost per sample along an ISS-like TLE orbit, and the orbit table's accuracy.

Per sample (µs, mean over a run at 1 kHz of sim time, block refills included): today's
dipole on the circular orbit (evaluated directly), the orbit table of SGP4 + IGRF-14
(``msm_ros.environment.orbit_table.OrbitTable``, 10 s knots, cubic spline) and, for scale,
one direct IGRF call (``ppigrf``, what a sample would cost without the table). Accuracy:
max |B_table − B_direct| (nT) and |r_table − r_direct| (m) at random times over 5000 s.

    python benchmarks/space_field.py [--samples 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from harness import emit
from msm_ros.environment.geomagnetic import DipoleOrbitField
from msm_ros.environment.igrf import igrf_ecef
from msm_ros.environment.orbit import ISS_LIKE_TLE, TleOrbit
from msm_ros.environment.orbit_table import OrbitTable


def per_sample_us(evaluate, samples: int, rate: float = 1000.0) -> float:
    start = time.perf_counter()
    for k in range(samples):
        evaluate(k / rate)
    return (time.perf_counter() - start) / samples * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=20000)
    args = parser.parse_args()
    orbit, dipole = TleOrbit(ISS_LIKE_TLE), DipoleOrbitField()
    table = OrbitTable(orbit, 'igrf', dipole, orbit.start)
    # a block refill every 6000 s of sim time: amortize it over a run that crosses one
    refill = time.perf_counter()
    table.state(7000.0)
    refill_s = time.perf_counter() - refill
    table = OrbitTable(orbit, 'igrf', dipole, orbit.start)
    times = np.sort(np.random.default_rng(0).uniform(0.0, 5000.0, 500))
    direct_r, direct_b, _ = OrbitTable(orbit, 'igrf', dipole, orbit.start).knots(times)
    rows = np.array([np.hstack(table.state(t)) for t in times])
    start = time.perf_counter()
    for _ in range(3):
        igrf_ecef(direct_r[0], orbit.start)
    direct_us = (time.perf_counter() - start) / 3 * 1e6
    emit('space_field',
         dipole_us=per_sample_us(dipole.inertial, args.samples),
         table_us=per_sample_us(table.inertial, args.samples),
         block_refill_s=refill_s, direct_igrf_us=direct_us,
         field_error_nt=float(np.max(np.linalg.norm(rows[:, 3:] - direct_b, axis=1)) * 1e9),
         position_error_m=float(np.max(np.linalg.norm(rows[:, :3] - direct_r, axis=1))))


if __name__ == '__main__':
    main()
