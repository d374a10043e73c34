# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The vectorized campaign runner against the scalar plant path, on the same cases.

A campaign of B bodies (default 10⁴) around the paper's case: σ = diag(10, 5, 1) kg·m² ±10 %
per moment, 2kC' uniform in ±[0.05, 0.2] s, L(0) = (1, 0.1, 0.1) N·m·s + N(0, 0.1²), a
quarter with gyro noise (1e-4 rad/s), a quarter with a gyro bias, control period = dt =
0.1 s, ``--duration`` s of sim time. One body-step is one control period of one body.

1. ``msm_ros.campaign.batch.run_batch`` on all B cases (setup and metrics included):
   body-steps per second of wall time and of this process's CPU time (the machine is
   shared: the CPU figure is what an idle machine would give), and the peak RSS growth
   over the run divided by B (memory per body; ``ru_maxrss``).
2. The scalar plant path of the same run: ``RigidBodyPlant.advance`` with the law's float
   torque (``MetriplecticLaw.torque_floats``) per period, the cheapest scalar loop of the
   same physics (no gyro model, no pipeline), on the first ``--scalar-bodies`` cases:
   body-steps per second. With ``msm_ros.campaign.scalar`` installed (the reference runner
   of the sweep branch) its ``run_scalar`` is timed on the same cases too.

    python benchmarks/campaign.py [--bodies 10000] [--duration 20] [--scalar-bodies 20]
"""

from __future__ import annotations

import argparse
import importlib.util
import resource
import time

import numpy as np

from harness import emit
from msm_ros.campaign.batch import run_batch
from msm_ros.campaign.schema import Case
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor


def campaign(bodies: int, duration: float, seed: int = 0) -> list[Case]:
    rng = np.random.default_rng(seed)
    gains = rng.choice([-1.0, 1.0], bodies) * rng.uniform(0.05, 0.2, bodies)
    inertia = np.array([10.0, 5.0, 1.0]) * rng.uniform(0.9, 1.1, (bodies, 3))
    momenta = np.array([1.0, 0.1, 0.1]) + 0.1 * rng.normal(size=(bodies, 3))
    return [Case(gain=float(gains[b]), duration=duration, inertia=tuple(inertia[b].tolist()),
                 initial_angular_momentum=tuple(momenta[b].tolist()),
                 gyro_noise_std=1e-4 if b % 4 == 1 else 0.0,
                 gyro_bias=(2e-4, -1e-4, 5e-5) if b % 4 == 2 else (0.0, 0.0, 0.0), seed=b)
            for b in range(bodies)]


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


def scalar_plant(cases: list[Case]) -> tuple[float, float]:
    """(wall, CPU) seconds of the scalar plant path of ``cases`` (plant + float torque per
    period)."""
    start, cpu = time.perf_counter(), time.process_time()
    for case in cases:
        inertia = InertiaTensor.from_values(case.inertia)
        law = MetriplecticLaw(inertia, case.gain)
        plant = RigidBodyPlant(inertia, np.array(case.initial_angular_momentum), case.dt)
        for _ in range(int(round(case.duration / case.control_period))):
            plant.advance(law.torque_floats(plant.angular_velocity.tolist()),
                          case.control_period)
    return time.perf_counter() - start, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bodies', type=int, default=10_000, help='B, bodies in the batch')
    parser.add_argument('--duration', type=float, default=20.0, help='sim seconds per body')
    parser.add_argument('--scalar-bodies', type=int, default=20,
                        help='cases of the same campaign timed on the scalar paths')
    args = parser.parse_args()
    cases = campaign(args.bodies, args.duration)
    steps = int(round(args.duration / cases[0].control_period))
    rss_before = peak_rss_bytes()
    start, cpu = time.perf_counter(), time.process_time()
    rows = run_batch(cases)
    batch_s, batch_cpu = time.perf_counter() - start, time.process_time() - cpu
    memory = (peak_rss_bytes() - rss_before) / args.bodies
    work = args.bodies * steps
    sample = cases[:args.scalar_bodies]
    scalar_s, scalar_cpu = scalar_plant(sample)
    scalar_work = len(sample) * steps
    speedup = (work / batch_cpu) / (scalar_work / scalar_cpu)  # CPU: the load cancels
    reference_speedup = None
    if importlib.util.find_spec('msm_ros.campaign.scalar') is not None:
        from msm_ros.campaign.scalar import run_scalar
        cpu = time.process_time()
        run_scalar(sample)
        reference_speedup = (work / batch_cpu) / (scalar_work / (time.process_time() - cpu))
    aligned = float(np.mean([row['aligned'] for row in rows]))
    print(f'batch of {args.bodies} bodies × {steps} periods: {batch_s:.2f} s wall, '
          f'{batch_cpu:.2f} s CPU: {work / batch_s:.3g} body-steps/s wall, '
          f'{work / batch_cpu:.3g} per CPU second; {memory:.0f} B of peak RSS per body '
          f'({aligned:.0%} aligned at {args.duration:g} s)')
    print(f'scalar plant path ({len(sample)} of the same cases): {scalar_work / scalar_s:.3g} '
          f'body-steps/s wall, {scalar_work / scalar_cpu:.3g} per CPU second; '
          f'batch ÷ scalar (CPU) = {speedup:.1f}×')
    if reference_speedup is not None:
        print(f'batch ÷ the scalar reference runner run_scalar (CPU) = {reference_speedup:.1f}×')
    emit('campaign', bodies=args.bodies, steps=steps, batch_s=batch_s, batch_cpu_s=batch_cpu,
         batch_body_steps_per_s=work / batch_s,
         batch_body_steps_per_cpu_s=work / batch_cpu,
         scalar_body_steps_per_s=scalar_work / scalar_s,
         scalar_body_steps_per_cpu_s=scalar_work / scalar_cpu, speedup=speedup,
         reference_speedup=reference_speedup, memory_bytes_per_body=memory)


if __name__ == '__main__':
    main()
