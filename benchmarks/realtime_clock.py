# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Does the realtime simulator keep time? sim/wall factor and step-interval tail at 1 kHz.

The ``simulator`` node (mode realtime, real_time_factor 1) runs in this process on the
EventsExecutor, as ``msm_simulator`` spins; the steady-clock time of every step is taken
(the plant's ``step``, wrapped). Printed: the factor sim s / wall s over ``--seconds``
after a warm-up (least-squares slope and end to end), the step-interval p50/p99/max, and the
pacer's overruns (steps caught up late) and slipped steps. ``--baseline`` runs the same
before with one step per timer tick and missed ticks given up (the pacing before the
deadline pacer), for comparison in the same conditions.

    python benchmarks/realtime_clock.py [--seconds 120] [--rate 1000] [--baseline]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import rclpy
from rclpy.parameter import Parameter

from harness import emit, isolate_dds, percentiles
from msm_ros.nodes import runtime
from msm_ros.nodes.simulator import SimulatorNode
from msm_ros.simulator.pacing import Pacer

WARM_UP = 2.0  # s: start-up and discovery, not measured


def measure(seconds: float, rate: float, *, baseline: bool) -> dict:
    """One run: the figures of the steps after the warm-up."""
    period = 1.0 / rate
    node = SimulatorNode(log_summary=False, parameter_overrides=[
        Parameter('mode', value='realtime'), Parameter('control_period', value=period),
        Parameter('dt', value=period), Parameter('duration', value=WARM_UP + seconds)])
    if baseline:  # one step per tick, a missed tick lost: timer-tick pacing
        node.pacer = Pacer(period, burst=1, max_lag=1e-9)
    times: list[int] = []
    step = node.core.step

    def timed(torque) -> None:
        times.append(time.monotonic_ns())
        step(torque)

    node.core.step = timed
    executor = runtime.make_executor(events=True)
    executor.add_node(node)
    started = time.process_time()
    try:
        runtime.spin(executor, node.finished)
    finally:
        cpu = time.process_time() - started
        overruns, slipped = node.pacer.overruns, node.pacer.slipped
        executor.shutdown()
        node.destroy_node()
    wall = np.asarray(times, dtype=float) / 1e9
    kept = wall[int(WARM_UP * rate):]
    sim = np.arange(kept.size) * period
    slope = float(np.polyfit(kept - kept[0], sim, 1)[0])
    intervals = np.diff(kept)
    return {'factor': slope, 'factor_end_to_end': float(sim[-1] / (kept[-1] - kept[0])),
            'steps': int(kept.size), 'interval': percentiles(intervals),
            'overruns': overruns, 'slipped_steps': slipped,
            'cpu_percent': 100.0 * cpu / float(wall[-1] - wall[0])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=120.0, help='measured wall s')
    parser.add_argument('--rate', type=float, default=1000.0, help='steps per s')
    parser.add_argument('--baseline', action='store_true',
                        help='also run timer-tick pacing first')
    args = parser.parse_args()
    isolate_dds()
    runtime.init()
    try:
        figures = {'deadline': measure(args.seconds, args.rate, baseline=False)}
        if args.baseline:
            figures['timer_ticks'] = measure(args.seconds, args.rate, baseline=True)
    finally:
        rclpy.try_shutdown()
    deadline = figures['deadline']
    emit('realtime_clock', seconds=args.seconds, rate_hz=args.rate, load=os.getloadavg(),
         factor_error=abs(deadline['factor'] - 1.0), **figures)


if __name__ == '__main__':
    main()
