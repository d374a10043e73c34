# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Gauss–Legendre against scipy's DOP853 on the paper case, and H over 10⁶ plant steps.

1. Cost of accuracy: right-hand-side evaluations needed for a final-state error ≤ 1e-10
   (max norm, N·m·s) on the continuous MSM (eq. MPdotL, ``MetriplecticField``), paper case
   σ = diag(10, 5, 1) kg·m², 2kC' = 0.1 s, L(0) = (1, 0.1, 0.1) N·m·s, t = 0…T. Gauss–Legendre
   with s stages at several fixed h (simplified Newton started from the previous step's
   collocation polynomial; the Jacobian, once per step, is counted separately) against
   DOP853 at several rtol. Reference: DOP853 at rtol 2.3e-14, checked against 4-stage GL.
2. H over 10⁶ steps of ``RigidBodyPlant`` (the float fast path, GL2, dt = 0.1 s): the free
   body (H conserved: |H − H₀|), and the simulator's own loop with the MSM torque held
   over each 0.1 s control period (the energy-audit residual |H − H₀ − W_servo|).

    python benchmarks/integrator.py [--horizon 200] [--steps 1000000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from harness import emit
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])
GAIN, L0, TARGET = 0.1, np.array([1.0, 0.1, 0.1]), 1e-10


class Counted:
    """The MSM field, counting evaluations (a stack of s stages counts s)."""

    def __init__(self) -> None:
        self.field = MetriplecticLaw(PAPER, GAIN).field
        self.evaluations = self.jacobians = 0

    def __call__(self, y):
        self.evaluations += 1 if np.ndim(y) == 1 else len(y)
        return self.field(y)

    def jacobian(self, y):
        self.jacobians += 1
        return self.field.jacobian(y)


def gauss_legendre(stages: int, h: float, horizon: float) -> dict:
    method, f = GaussLegendre(stages), Counted()
    steps = int(round(horizon / h))
    y, start, energy0, drift = L0.copy(), None, PAPER.hamiltonian(L0), 0.0
    for _ in range(steps):
        step = method.step(f, y, h, start)
        start = method.predict(step.stage_derivatives, h)
        y = step.y
        drift = max(drift, abs(PAPER.hamiltonian(y) - energy0))
    return {'stages': stages, 'h': h, 'y': y, 'evaluations': f.evaluations,
            'jacobians': f.jacobians, 'max_energy_error': float(drift)}


def dop853(rtol: float, horizon: float) -> dict:
    f = Counted()
    sol = solve_ivp(lambda t, y: f(y), (0.0, horizon), L0, method='DOP853', rtol=rtol,
                    atol=rtol * 1e-3)
    return {'rtol': rtol, 'y': sol.y[:, -1], 'evaluations': int(sol.nfev),
            'max_energy_error': float(np.max(np.abs(PAPER.hamiltonian(sol.y.T)
                                                    - PAPER.hamiltonian(L0))))}


def cheapest(runs: list[dict], reference: np.ndarray) -> dict | None:
    for run in runs:
        run['error'] = float(np.max(np.abs(run.pop('y') - reference)))
    good = [run for run in runs if run['error'] <= TARGET]
    return min(good, key=lambda run: run['evaluations']) if good else None


def energy_audit(steps: int) -> dict:
    free, loop = RigidBodyPlant(PAPER, L0, 0.1), RigidBodyPlant(PAPER, L0, 0.1)
    zero = np.zeros(3)
    start = time.perf_counter()
    for _ in range(steps):
        free.advance(zero, 0.1)
    middle = time.perf_counter()
    law = MetriplecticLaw(PAPER, GAIN)
    for _ in range(steps):
        loop.advance(law.torque(loop.angular_velocity), 0.1)
    end = time.perf_counter()
    return {'steps': steps, 'free_energy_error_J': abs(free.energy - free.initial_energy),
            'free_us_per_step': 1e6 * (middle - start) / steps,
            'audit_residual_J': abs(loop.energy - loop.initial_energy - loop.servo_work),
            'energy_change_J': loop.energy - loop.initial_energy,
            'us_per_step': 1e6 * (end - middle) / steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--horizon', type=float, default=200.0, help='T, s')
    parser.add_argument('--steps', type=int, default=1_000_000, help='plant steps for H')
    args = parser.parse_args()
    T = args.horizon
    reference = dop853(2.3e-14, T)['y']
    check = gauss_legendre(4, 0.05, T)['y']
    print(f'reference DOP853 rtol 2.3e-14 vs GL4 h=0.05: {np.max(np.abs(check - reference)):.1e}')
    gl_runs = [gauss_legendre(s, h, T) for s, hs in
               ((2, (0.08, 0.04, 0.02)), (3, (0.4, 0.25, 0.1)), (4, (1.0, 0.8, 0.5)),
                (5, (2.0, 1.6, 1.0)), (6, (4.0, 2.5, 2.0))) for h in hs]
    dop_runs = [dop853(rtol, T) for rtol in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13)]
    best_dop = cheapest(dop_runs, reference)
    best_gl = {s: cheapest([r for r in gl_runs if r['stages'] == s], reference)
               for s in (2, 3, 4, 5, 6)}
    for run in gl_runs:
        print(f'GL{run["stages"]} h={run["h"]:<6} evaluations {run["evaluations"]:7d} '
              f'(+{run["jacobians"]} Jacobians) error {run["error"]:.1e} '
              f'max|H−H0| {run["max_energy_error"]:.1e} J')
    for run in dop_runs:
        print(f'DOP853 rtol={run["rtol"]:.0e} evaluations {run["evaluations"]:7d} '
              f'error {run["error"]:.1e} max|H−H0| {run["max_energy_error"]:.1e} J')
    ratios = {s: (b['evaluations'] / best_dop['evaluations'] if b and best_dop else None)
              for s, b in best_gl.items()}
    for s, ratio in ratios.items():
        print(f'1e-10 at T={T:g} s: GL{s} needs {ratio:.2f}× the evaluations of DOP853'
              if ratio else f'GL{s}: no step in the grid reaches 1e-10')
    audit = energy_audit(args.steps)
    print(f'{audit["steps"]} free-body plant steps (dt 0.1 s): |H − H0| = '
          f'{audit["free_energy_error_J"]:.1e} J, {audit["free_us_per_step"]:.1f} µs/step')
    print(f'{audit["steps"]} plant steps (dt 0.1 s, MSM torque): |H − H0 − W| = '
          f'{audit["audit_residual_J"]:.1e} J (H − H0 = {audit["energy_change_J"]:+.2e} J), '
          f'{audit["us_per_step"]:.1f} µs/step')
    emit('integrator', horizon=T, target_error=TARGET, dop853=best_dop,
         gauss_legendre={str(s): b for s, b in best_gl.items()},
         evaluation_ratio={str(s): r for s, r in ratios.items()}, energy_audit=audit)


if __name__ == '__main__':
    main()
