# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The hold choice, measured: plain zero-order hold against the energy-conserving hold, both ways.

The closed loop is the real controller logic (:class:`~msm_ros.controller.core.ControllerCore`,
hold period and step taken from the stamps: ``hold_period 0``, ``hold_step 0``) driving the
simulator's body (:class:`~msm_ros.simulator.core.SimulatorCore`: the Gauss–Legendre plant,
dt = control period = 0.1 s, the gyro model, the IMU delay line, the actuator model), with no
DDS in between, for the paper's six cases (2kC' = ±0.1 s, L(0) = (1, .1, .1), (.1, 1, .1),
(.1, .1, 1) N·m·s) under each condition:

* ``ideal``: exact gyro, lockstep;
* ``ideal (hold set by hand)``: the same with ``hold_period`` = ``hold_step`` = 0.1 s set to
  match the simulator (the first sample of a stream has no previous stamp: from the stamps it
  is held plainly);
* ``noise``: gyro white noise 1e-3 rad/s per axis and sample;
* ``bias``: an uncorrected gyro bias (1, −1, 0.5)·1e-3 rad/s;
* ``latency``: the IMU sample delivered one period late (realtime mode, 0.1 s);
* ``limit``: controller ``torque_limit`` and the simulator's ``actuator_torque_limit`` at 20 %
  of the case's peak ideal demand;
* ``period 0.2 s (…)``: the simulator's period and dt changed to 0.2 s, the controller's hold
  from the stamps, or left set by hand to the old 0.1 s.

Per run: the largest relative energy drift max|H/H₀ − 1|, the time to 1° (L within 1° of the
target principal axis for good; None = not within the run), the peak |τ| and the RMS |τ| over
the last fifth of the run (the residual torque the noise or bias leaves), N·m. The table has
one row per condition and hold, worst drift and slowest alignment over the six cases.

    python benchmarks/hold_choice.py [--duration 1500] [--cases 0,1,2,3,4,5]
        [--conditions ideal,noise,...]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from harness import emit
from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import controller_specs
from msm_ros.law.convergence import alignment_angles, settling_time
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from msm_ros.units import NS_PER_S

CASES = [(gain, momentum) for gain in (0.1, -0.1)
         for momentum in ((1.0, 0.1, 0.1), (0.1, 1.0, 0.1), (0.1, 0.1, 1.0))]
#: condition → (simulator options, controller options)
CONDITIONS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    'ideal': ({}, {}),
    'ideal (hold set by hand)': ({}, {'hold_period': 0.1, 'hold_step': 0.1}),
    'noise': ({'gyro_noise_std': 1e-3}, {}),
    'bias': ({'gyro_bias': [1e-3, -1e-3, 5e-4]}, {}),
    'latency': ({'latency': 0.1}, {}),
    'limit': ({}, {}),  # the limits set per case from the ideal peak demand
    'period 0.2 s (hold from the stamps)': ({'control_period': 0.2, 'dt': 0.2}, {}),
    'period 0.2 s (hold set to 0.1 s)': ({'control_period': 0.2, 'dt': 0.2},
                                         {'hold_period': 0.1, 'hold_step': 0.1}),
}
LIMIT_FRACTION = 0.2


def run(gain: float, momentum: tuple[float, ...], duration: float, *, hold: bool,
        simulator: Mapping[str, Any], controller: Mapping[str, Any] | None = None,
        torque_limit: float = 0.0) -> dict[str, Any]:
    """One closed loop; the figures of the module docstring."""
    realtime = bool(simulator.get('latency'))
    body = SimulatorCore(parse_parameters(simulator_specs(), {
        'initial_angular_momentum': list(momentum), 'duration': duration,
        'mode': 'realtime' if realtime else 'lockstep', 'seed': 7,
        'actuator_torque_limit': torque_limit, **simulator}), lockstep=not realtime)
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), {
        'gain': gain, 'energy_conserving_hold': hold, 'hold_period': 0.0, 'hold_step': 0.0,
        'torque_limit': torque_limit, **(controller or {})}))
    torque = (0.0, 0.0, 0.0)
    momenta, sizes = [body.plant.momentum], []
    while not body.done:
        sample = body.measure()
        if sample is not None:
            reply = servo.on_sample(sample.stamp_ns, 'body', sample.omega,
                                    now=body.sim_ns / NS_PER_S)
            if reply.action is Action.PUBLISH and reply.torque is not None:
                torque = reply.torque
        body.step(torque)
        momenta.append(body.plant.momentum)
        sizes.append(math.sqrt(sum(t * t for t in torque)))
    states = np.array(momenta)
    energy = body.plant.inertia.hamiltonian(states)
    axis = 2 if gain > 0 else 0  # major axis for a positive gain, minor for a negative one
    angles = np.degrees(alignment_angles(states, body.plant.inertia, axis))
    times = np.arange(states.shape[0]) * body.period_ns / NS_PER_S
    tail = np.array(sizes[-max(len(sizes) // 5, 1):])
    return {'drift': float(np.max(np.abs(energy / energy[0] - 1.0))),
            't_1deg': settling_time(times, angles, 1.0),
            'peak_torque': float(max(sizes)), 'residual_torque': float(np.sqrt(np.mean(tail ** 2)))}


def _worst(rows: list[dict[str, Any]]) -> dict[str, Any]:
    times = [r['t_1deg'] for r in rows]
    return {'drift': max(r['drift'] for r in rows),
            't_1deg': None if None in times else max(times),
            'peak_torque': max(r['peak_torque'] for r in rows),
            'residual_torque': max(r['residual_torque'] for r in rows)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=1500.0, help='sim seconds per run')
    parser.add_argument('--cases', default='0,1,2,3,4,5', help='indices into the six cases')
    parser.add_argument('--conditions', default=','.join(CONDITIONS),
                        help='comma-separated names of CONDITIONS to run')
    args = parser.parse_args()
    names = args.conditions.split(',')
    unknown = [name for name in names if name not in CONDITIONS]
    if unknown:
        parser.error(f'unknown condition(s) {unknown}; choose from {list(CONDITIONS)}')
    chosen = [CASES[int(i)] for i in args.cases.split(',')]
    table: dict[str, dict[str, Any]] = {}
    per_case: list[dict[str, Any]] = []
    for condition in names:
        simulator, controller = CONDITIONS[condition]
        for hold in (False, True):
            rows = []
            for index, (gain, momentum) in enumerate(chosen):
                limit = 0.0
                if condition == 'limit':
                    ideal = run(gain, momentum, args.duration, hold=False, simulator={})
                    limit = LIMIT_FRACTION * ideal['peak_torque']
                row = run(gain, momentum, args.duration, hold=hold, simulator=simulator,
                          controller=controller, torque_limit=limit)
                rows.append(row)
                per_case.append({'condition': condition, 'energy_conserving': hold,
                                 'case': index, **row})
            table[f'{condition}/{"energy-conserving" if hold else "plain"}'] = _worst(rows)
    print(f'{"condition/hold":<42}{"max|ΔH/H0|":>12}{"t(1°) s":>10}{"peak|τ|":>11}'
          f'{"resid|τ|":>11}')
    for name, row in table.items():
        settle = 'never' if row['t_1deg'] is None else f'{row["t_1deg"]:.1f}'
        print(f'{name:<42}{row["drift"]:>12.2e}{settle:>10}{row["peak_torque"]:>11.3e}'
              f'{row["residual_torque"]:>11.3e}')
    emit('hold_choice', duration_s=args.duration, table=table, per_case=per_case)


if __name__ == '__main__':
    main()
