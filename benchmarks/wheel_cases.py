# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's six cases driven by reaction wheels against the wrench path (docs/actuation.md).

    python benchmarks/wheel_cases.py

Per case and wheel set (3 orthogonal, a 4-wheel pyramid at 30° elevation; J_s = 0.05 kg·m²,
Ω_max = 600 rad/s, u_max = 1 N·m): the time to 1° for both paths, their relative H drift at
that time (+5 %), the peak wheel speed, the motor energy ∫Σ|uΩ| dt and the feasibility
prediction of the peak speed; then the small-wheel saturation case (figures 5–6). Pure
loops (ω and Ω exact each 0.1 s), no ROS.
"""

from __future__ import annotations

import numpy as np

from msm_ros.apps.paper import CASES, PAPER_INERTIA
from msm_ros.law.convergence import alignment_angles, settling_time
from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.wheels import WheelAllocator, simulate_wheel_loop, wheel_feasibility

SIGMA = InertiaTensor.from_values(PAPER_INERTIA)
_S, _C = np.sin(np.radians(30.0)), np.cos(np.radians(30.0))
SETS = {'3 orthogonal': np.eye(3),
        '4 pyramid': np.array([[_C, 0.0, _S], [0.0, _C, _S], [-_C, 0.0, _S], [0.0, -_C, _S]]).T}


def _aligned(times, momenta, law) -> float | None:
    angles = np.degrees(alignment_angles(momenta, SIGMA, law.target.index))
    return settling_time(times, angles, 1.0)


def main() -> None:
    print('| case | wheels | t(1°) wheels / wrench, s | ΔH/H wheels / wrench | peak |Ω| '
          '(predicted), rad/s | motor energy, J |')
    print('|---|---|---|---|---|---|')
    for case in CASES:
        law = case.law(SIGMA)
        rigid = RigidBodyPlant(SIGMA, np.array(case.initial), 0.1)
        path = [rigid.momentum.copy()]
        for _ in range(10000):
            rigid.advance(law.torque(rigid.angular_velocity), 0.1)
            path.append(rigid.momentum.copy())
        times, path_array = 0.1 * np.arange(len(path)), np.array(path)
        reference = _aligned(times, path_array, law)
        duration = 1.05 * reference
        end = int(round(duration / 0.1))
        wrench_drift = SIGMA.hamiltonian(path_array[end]) / SIGMA.hamiltonian(path[0]) - 1.0
        for name, axes in SETS.items():
            wheels = WheelSet.from_values(axes, 0.05)
            n = wheels.count
            plant = GyrostatPlant(SIGMA, wheels, WheelLimits.from_values(
                n, torque=1.0, speed=600.0), case.initial, np.zeros(n), 0.1)
            allocator = WheelAllocator(wheels, np.ones(n), np.full(n, 600.0), np.zeros(n),
                                       0.1, np.zeros(n), inertia=SIGMA)
            t, momenta, _ = simulate_wheel_loop(law, plant, allocator, duration)
            verdict = wheel_feasibility(law, case.initial, wheels, np.full(n, 600.0),
                                        duration=duration)
            drift = plant.energy / plant.initial_energy - 1.0
            print(f'| {case.name} | {name} | {_aligned(t, momenta, law):.1f} / {reference:.1f} | '
                  f'{drift:+.1e} / {wrench_drift:+.1e} | {np.max(plant.peak_speeds):.1f} '
                  f'({np.max(verdict.peak_speeds):.1f}) | {plant.motor_energy:.3g} |', flush=True)
    case = CASES[2]
    small = WheelSet.from_values(np.eye(3), 0.01)
    verdict = wheel_feasibility(case.law(SIGMA), case.initial, small, np.full(3, 100.0))
    print(f'\nsmall wheels (J_s = 0.01 kg·m², Ω_max = 100 rad/s), {case.name}: feasible '
          f'{verdict.feasible}, wheel {verdict.saturating_wheel} past Ω_max at '
          f'{verdict.saturation_time} s, |h| = {verdict.total_momentum:.3f}, target |L| = '
          f'{verdict.target_momentum:.3f}, final |h − L| = {verdict.final_wheel_momentum:.3f} '
          f'N·m·s (capacity {0.01 * 100.0:.2f} per wheel)')


if __name__ == '__main__':
    main()
