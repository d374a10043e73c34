# SPDX-License-Identifier: Apache-2.0
"""Actuation costs, measured in one run: allocation per sample, and lockstep steps/s with the
allocator in the loop against without.

* ``allocation_us``: the allocator node's per-wrench core (:class:`AllocatorCore`
  ``on_wrench``: checks, minimum-norm allocation over 4 wheels on a pyramid with the cached
  pseudo-inverse, common-factor saturation, the diagnostics window), µs per sample, median
  of ``--trials`` timings of ``--samples`` calls; also the bare ``Allocator.allocate``.
* ``wheel_allocation_us``: the same core with ``actuator_type: wheels`` (4 wheels).
* ``lockstep``: msm_graph's composition (one EventsExecutor) for ``--steps`` lockstep steps,
  simulator + controller (``wrench``) against simulator + controller + allocator
  (``--allocator``: wrench → allocator → joint_commands → simulator) and with wheels
  (``--wheels``: the gyrostat, joint_states back), alternating them in each trial;
  steps/s counted from the first reply (discovery excluded), medians over the trials, and
  the ratio with ÷ without of each trial.

    python benchmarks/actuation.py [--samples 20000] [--steps 3000] [--trials 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
import rclpy
from rclpy.parameter import Parameter

from harness import emit, isolate_dds
from msm_ros.allocator.core import AllocatorCore
from msm_ros.allocator.parameters import allocator_specs
from msm_ros.servo.allocation import ActuatorSet, Allocator
from msm_ros.servo.spec import parse_parameters

E = math.radians(30.0)
PYRAMID = {'joints': ['w1', 'w2', 'w3', 'w4'],
           'actuator_axes': [math.cos(E), 0.0, -math.cos(E), 0.0, 0.0, math.cos(E), 0.0,
                             -math.cos(E), math.sin(E), math.sin(E), math.sin(E), math.sin(E)],
           'actuator_limits': [10.0]}


def allocation_us(samples: int, trials: int) -> dict[str, float]:
    stage = AllocatorCore(parse_parameters(allocator_specs(), PYRAMID))
    allocator = Allocator(ActuatorSet.from_values(np.reshape(PYRAMID['actuator_axes'], (3, 4)),
                                                  10.0))
    torques = [tuple(t) for t in np.random.default_rng(0).normal(scale=1e-3,
                                                                 size=(samples, 3)).tolist()]
    timings: dict[str, list[float]] = {'stage': [], 'allocate': []}
    for _ in range(trials):
        start = time.perf_counter()
        for torque in torques:
            stage.on_wrench('body', torque, now=0.0)
        timings['stage'].append((time.perf_counter() - start) / samples * 1e6)
        start = time.perf_counter()
        for torque in torques:
            allocator.allocate(torque)
        timings['allocate'].append((time.perf_counter() - start) / samples * 1e6)
    return {name: statistics.median(values) for name, values in timings.items()}


def wheel_allocation_us(samples: int, trials: int) -> float:
    """The allocator core with ``actuator_type: wheels`` (4 wheels on the pyramid), µs per
    wrench: cancellation, the workless hold's two gyrostat predictions, the common factor."""
    stage = AllocatorCore(parse_parameters(allocator_specs(), {**PYRAMID,
                                                               'actuator_type': 'wheels'}))
    stage.on_wheel_state(0, (), (50.0, -20.0, 10.0, 30.0), now=0.0)
    stage.on_imu(0, (0.1, 0.02, 0.05), now=0.0)
    torques = [tuple(t) for t in np.random.default_rng(0).normal(scale=1e-3,
                                                                 size=(samples, 3)).tolist()]
    timings = []
    for _ in range(trials):
        start = time.perf_counter()
        for torque in torques:
            stage.on_wrench('body', torque, now=0.0)
        timings.append((time.perf_counter() - start) / samples * 1e6)
    return statistics.median(timings)


def lockstep_rate(steps: int, allocator: bool, wheels: bool = False,
                  simulator_parameters: tuple[Parameter, ...] = ()) -> float:
    """Steps/s of one in-process lockstep run (msm_graph's composition)."""
    from msm_ros.nodes import runtime
    from msm_ros.nodes.allocator import AllocatorNode
    from msm_ros.nodes.controller import ControllerNode
    from msm_ros.nodes.simulator import SimulatorNode
    rclpy.init()
    shared = [Parameter(name, value=value) for name, value in PYRAMID.items()]
    simulator = SimulatorNode(log_summary=False, parameter_overrides=[
        *shared, Parameter('duration', value=steps * 0.1 + 1.0),
        Parameter('actuation', value='wheels' if wheels else 'motors' if allocator
                  else 'wrench'), *simulator_parameters])
    nodes = [simulator, ControllerNode()]
    if allocator or wheels:
        nodes.append(AllocatorNode(parameter_overrides=shared + (
            [Parameter('actuator_type', value='wheels')] if wheels else [])))
    executor = runtime.make_executor(events=True)
    for node in nodes:
        executor.add_node(node)
    try:
        runtime.spin_until(executor, lambda: simulator.steps >= 1, 30.0)
        first, start = simulator.steps, time.perf_counter()
        runtime.spin_until(executor, lambda: simulator.steps >= first + steps, 600.0)
        return (simulator.steps - first) / (time.perf_counter() - start)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--samples', type=int, default=20000)
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--trials', type=int, default=3)
    options = parser.parse_args()
    isolate_dds()
    cost = allocation_us(options.samples, options.trials)
    wheel_cost = wheel_allocation_us(options.samples // 10, options.trials)
    rates: dict[str, list[float]] = {'wrench': [], 'allocator': [], 'wheels': []}
    for _ in range(options.trials):
        for mode in rates:
            rates[mode].append(lockstep_rate(options.steps, mode == 'allocator',
                                             mode == 'wheels'))
    ratios = {mode: [a / w for w, a in zip(rates['wrench'], rates[mode], strict=True)]
              for mode in ('allocator', 'wheels')}
    emit('actuation', allocation_us=cost['stage'], allocate_us=cost['allocate'],
         wheel_allocation_us=wheel_cost,
         lockstep_steps_per_s=statistics.median(rates['wrench']),
         allocator_steps_per_s=statistics.median(rates['allocator']),
         allocator_ratio=statistics.median(ratios['allocator']),
         wheels_steps_per_s=statistics.median(rates['wheels']),
         wheels_ratio=statistics.median(ratios['wheels']),
         spread={mode: [min(v), max(v)] for mode, v in rates.items()})


if __name__ == '__main__':
    main()
