"""Lockstep steps/s against the transport's own limit, measured in one run.

Baseline: raw rclpy ping-pong, Imu → WrenchStamped → back, with the QoS of the MSM topics
and preallocated messages, the echo doing nothing else. The MSM loop is the same exchange
with the physics and the torque law in the callbacks. Both are measured

* across two processes (echo / controller in a child process, same executor type), and
* inside one process (both nodes in one executor: the composition of ``msm_graph``),

and the ratio lockstep ÷ raw is printed for each, plus msm_graph ÷ raw two-process
ping-pong (the issue-6 target, ≥ 0.9). Trials alternate raw and lockstep runs; figures and
per-trial ratios are medians over the trials.

    python benchmarks/pingpong.py [--executor single|events] [--rounds 2000] [--trials 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from contextlib import contextmanager
from typing import Callable, Iterator

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu

import harness
from harness import (EXECUTORS, cpu_seconds, emit, isolate_dds, make_executor, percentiles, spawn,
                     spin_while, stop)
from msm_ros.nodes import runtime
from msm_ros.nodes.simulator import RELIABLE

_RESEND = 0.1  # s between re-sends of the first ping until discovery completes
_TIMEOUT = 120.0


class Echo(Node):
    """The raw controller: copies the Imu stamp into a preallocated WrenchStamped."""

    def __init__(self) -> None:
        super().__init__('raw_echo')
        self._out = WrenchStamped()
        self._out.header.frame_id = 'body'
        self._pub = self.create_publisher(WrenchStamped, 'ping_wrench', RELIABLE)
        self.create_subscription(Imu, 'ping_imu', self._on_imu, qos_profile_sensor_data)

    def _on_imu(self, msg: Imu) -> None:
        self._out.header.stamp = msg.header.stamp
        self._pub.publish(self._out)


class Pinger(Node):
    """The raw simulator: sends ping k+1 when the reply to ping k arrives; times each trip."""

    def __init__(self, rounds: int) -> None:
        super().__init__('raw_pinger')
        self.rounds = rounds
        self.cpu: Callable[[], float] = time.process_time  # CPU clock of the whole exchange
        self.cpu_first = self.cpu_last = 0.0
        self.count = 0
        self.trips = np.zeros(rounds)
        self.first = self.last = 0.0
        self._msg = Imu()
        self._msg.header.frame_id = 'body'
        self._pub = self.create_publisher(Imu, 'ping_imu', RELIABLE)
        self.create_subscription(WrenchStamped, 'ping_wrench', self._on_reply, RELIABLE)
        self._handshake = self.create_timer(_RESEND, self._send)
        self._send()

    def _send(self) -> None:
        self._msg.header.stamp.nanosec = self.count
        self._sent = time.perf_counter()
        self._pub.publish(self._msg)

    def _on_reply(self, msg: WrenchStamped) -> None:
        if msg.header.stamp.nanosec != self.count or self.done:
            return
        now = time.perf_counter()
        if self.count == 0:
            self._handshake.cancel()
            self.first, self.cpu_first = now, self.cpu()
        self.trips[self.count] = now - self._sent
        self.last = now
        if self.count == self.rounds - 1:
            self.cpu_last = self.cpu()
        self.count += 1
        if not self.done:
            self._send()

    @property
    def done(self) -> bool:
        return self.count >= self.rounds

    def figures(self) -> dict:
        return {'round_trips_per_s': (self.rounds - 1) / (self.last - self.first),
                'cpu_us_per_trip': 1e6 * (self.cpu_last - self.cpu_first) / (self.rounds - 1),
                **percentiles(self.trips[1:])}


def _cpu(child: subprocess.Popen | None) -> float:
    """CPU seconds of this process plus the child's: the cost of the exchange, load aside."""
    return time.process_time() + (0.0 if child is None else cpu_seconds(child.pid))


@contextmanager
def _exchange(kind: str, nodes: list[Node], child_role: str | None
              ) -> Iterator[tuple[Executor, subprocess.Popen | None]]:
    """``nodes`` in one executor of ``kind``, the far end in a child process if ``child_role``."""
    executor = make_executor(kind)
    child = None if child_role is None else spawn(
        sys.executable, __file__, '--role', child_role, '--executor', kind)
    try:
        for node in nodes:
            executor.add_node(node)
        yield executor, child
    finally:
        if child is not None:
            stop(child)
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()


def raw_pingpong(kind: str, rounds: int, separate: bool) -> dict:
    """Round trips/s of the raw exchange, echo in a child process or in this executor."""
    pinger = Pinger(rounds)
    with _exchange(kind, [pinger] if separate else [pinger, Echo()],
                   'echo' if separate else None) as (executor, child):
        pinger.cpu = lambda: _cpu(child)
        spin_while(executor, lambda: not pinger.done, _TIMEOUT)
        return pinger.figures()


def lockstep(kind: str, steps: int, separate: bool) -> dict:
    """Lockstep steps/s of SimulatorNode + ControllerNode (paper defaults, control period 0.1 s).

    Timed from the first completed step (after discovery) to the end of ``duration``.
    """
    from msm_ros.nodes.controller import ControllerNode
    from msm_ros.nodes.simulator import SimulatorNode
    simulator = SimulatorNode(parameter_overrides=[
        Parameter('duration', value=0.1 * steps), Parameter('control_period', value=0.1),
        Parameter('dt', value=0.1)])
    with _exchange(kind, [simulator] if separate else [simulator, ControllerNode()],
                   'controller' if separate else None) as (executor, child):
        spin_while(executor, lambda: simulator.steps < 1, _TIMEOUT)
        start, first, cpu = time.perf_counter(), simulator.steps, _cpu(child)
        executor.spin_until_future_complete(simulator.finished, timeout_sec=_TIMEOUT)
        elapsed, cpu = time.perf_counter() - start, _cpu(child) - cpu
        if not simulator.finished.done():
            raise TimeoutError('lockstep run did not finish')
        steps = simulator.steps - first
        return {'steps_per_s': steps / elapsed, 'cpu_us_per_step': 1e6 * cpu / steps,
                'missed_replies': simulator.missed_replies}


def serve(role: str, kind: str) -> None:
    """Child process: the echo or the MSM controller, spun as the msm_ros mains spin."""
    from msm_ros.nodes.controller import ControllerNode
    runtime.init()
    harness.serve(Echo() if role == 'echo' else ControllerNode(), kind)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--executor', choices=EXECUTORS, default='single')
    parser.add_argument('--rounds', type=int, default=2000,
                        help='round trips (and lockstep steps) per measurement')
    parser.add_argument('--trials', type=int, default=3, help='interleaved trials per run')
    parser.add_argument('--role', choices=('echo', 'controller'), help=argparse.SUPPRESS)
    args = parser.parse_args()
    isolate_dds()
    if args.role:
        serve(args.role, args.executor)
        return
    rclpy.init(args=['pingpong', '--ros-args', '--log-level', 'warn'])
    trials: list[dict] = []
    try:  # interleaved, so that a burst of load on the shared machine hits both sides
        for _ in range(args.trials):
            trial = {'raw_two_process': raw_pingpong(args.executor, args.rounds, True),
                     'lockstep_two_process': lockstep(args.executor, args.rounds, True),
                     'raw_one_process': raw_pingpong(args.executor, args.rounds, False),
                     'lockstep_graph': lockstep(args.executor, args.rounds, False)}
            trial['ratio_two_process'] = (trial['lockstep_two_process']['steps_per_s']
                                          / trial['raw_two_process']['round_trips_per_s'])
            trial['ratio_graph'] = (trial['lockstep_graph']['steps_per_s']
                                    / trial['raw_one_process']['round_trips_per_s'])
            trial['ratio_graph_vs_raw_two_process'] = (
                trial['lockstep_graph']['steps_per_s']
                / trial['raw_two_process']['round_trips_per_s'])
            trials.append(trial)
    finally:
        rclpy.try_shutdown()
    result = {key: _median(trials, key) for key in trials[0]}
    raw2, raw1 = result['raw_two_process'], result['raw_one_process']
    loop2, loop1 = result['lockstep_two_process'], result['lockstep_graph']
    print(f'executor {args.executor}, median of {args.trials} interleaved trials of '
          f'{args.rounds} rounds')
    print(f'two processes: raw ping-pong {raw2["round_trips_per_s"]:6.0f} round trips/s '
          f'(p50 {raw2["p50_ms"]:.3f} ms, p99 {raw2["p99_ms"]:.3f} ms); '
          f'msm_simulator+msm_controller lockstep {loop2["steps_per_s"]:6.0f} steps/s; '
          f'ratio {result["ratio_two_process"]:.3f}')
    print(f'one process:   raw ping-pong {raw1["round_trips_per_s"]:6.0f} round trips/s '
          f'(p50 {raw1["p50_ms"]:.3f} ms, p99 {raw1["p99_ms"]:.3f} ms); '
          f'msm_graph lockstep {loop1["steps_per_s"]:6.0f} steps/s; '
          f'ratio {result["ratio_graph"]:.3f}')
    print(f'msm_graph ÷ raw two-process ping-pong: {result["ratio_graph_vs_raw_two_process"]:.3f}')
    print(f'CPU per exchange (both sides, load-independent): raw {raw2["cpu_us_per_trip"]:.0f} µs '
          f'(2 proc) / {raw1["cpu_us_per_trip"]:.0f} µs (1 proc); lockstep '
          f'{loop2["cpu_us_per_step"]:.0f} µs (2 proc) / {loop1["cpu_us_per_step"]:.0f} µs '
          f'(msm_graph)')
    emit('pingpong', executor=args.executor, rounds=args.rounds, trials=args.trials, **result)


def _median(trials: list[dict], key: str):
    """Median over trials of a figure or of each figure of a dict (per-trial ratios kept)."""
    first = trials[0][key]
    if isinstance(first, dict):
        return {name: float(np.median([t[key][name] for t in trials])) for name in first}
    return float(np.median([t[key] for t in trials]))


if __name__ == '__main__':
    main()
