# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Lockstep steps/s against the transport's own limit, measured in one run.

Baseline: raw rclpy ping-pong, Imu → WrenchStamped → back, with the QoS of the MSM topics
and preallocated messages, the echo doing nothing else. The MSM loop is the same exchange
with the physics and the torque law in the callbacks. Both are measured

* across two processes (echo / controller in a child process, same executor type), and
* inside one process (both nodes in one executor: the composition of ``msm_graph``),

and the ratio lockstep ÷ raw ping-pong of the same process layout is printed for each (the
targets, ≥ 0.9), plus msm_graph ÷ raw two-process ping-pong for information.

The nodes themselves run on the wire path (:mod:`msm_ros.nodes.wire`: raw subscriptions,
serialized bytes published); the baseline of the targets stays the established raw
ping-pong on message objects. The ping-pong on bytes (``wire_*_process``) is measured in
the same trials as a stricter, informative baseline: what rclpy and DDS alone cost per
exchange when no message object is built. Trials alternate the runs; figures and per-trial
ratios are medians over the trials.

    python benchmarks/pingpong.py [--executor single|events] [--rounds 2000] [--trials 3]
                                  [--no-wire]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu

import harness
from harness import (
    EXECUTORS,
    cpu_seconds,
    emit,
    isolate_dds,
    make_executor,
    percentiles,
    spawn,
    spin_while,
    stop,
)
from msm_ros.nodes import runtime
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.simulator import RELIABLE, SimulatorNode
from msm_ros.nodes.wire import ImuDecoder, ImuEncoder, WrenchDecoder, WrenchEncoder

_QUATERNION, _OMEGA = (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0)  # the Pinger's Imu
_RESEND = 0.1  # s between re-sends of the first ping until discovery completes
_TIMEOUT = 120.0


class Echo(Node):
    """The raw controller: copies the Imu stamp into a preallocated WrenchStamped, or with
    ``wire`` decodes the serialized Imu and publishes the encoded wrench bytes."""

    def __init__(self, wire: bool = False) -> None:
        super().__init__('raw_echo')
        self._out = WrenchStamped()
        self._out.header.frame_id = 'body'
        self._decoder, self._encoder = ImuDecoder(), WrenchEncoder('body')
        self._pub = self.create_publisher(WrenchStamped, 'ping_wrench', RELIABLE)
        self.create_subscription(Imu, 'ping_imu', self._on_raw if wire else self._on_imu,
                                 qos_profile_sensor_data, raw=wire)

    def _on_imu(self, msg: Imu) -> None:
        self._out.header.stamp = msg.header.stamp
        self._pub.publish(self._out)

    def _on_raw(self, raw: bytes) -> None:
        self._pub.publish(self._encoder.encode(self._decoder.decode(raw)[0], 0.0, 0.0, 0.0))


class Pinger(Node):
    """The raw simulator: sends ping k+1 when the reply to ping k arrives; times each trip."""

    def __init__(self, rounds: int, wire: bool = False) -> None:
        super().__init__('raw_pinger')
        self._wire = wire
        self._imu, self._wrench = ImuEncoder('body'), WrenchDecoder()
        self.rounds = rounds
        self.cpu: Callable[[], float] = time.process_time  # CPU clock of the whole exchange
        self.cpu_first = self.cpu_last = 0.0
        self.count = 0
        self.trips = np.zeros(rounds)
        self.first = self.last = 0.0
        self._msg = Imu()
        self._msg.header.frame_id = 'body'
        self._pub = self.create_publisher(Imu, 'ping_imu', RELIABLE)
        self.create_subscription(WrenchStamped, 'ping_wrench', self._on_reply, RELIABLE,
                                 raw=wire)
        self._handshake = self.create_timer(_RESEND, self._send)
        self._send()

    def _send(self) -> None:
        if self._wire:
            sample = self._imu.encode(self.count, _QUATERNION, _OMEGA)
        else:
            self._msg.header.stamp.nanosec = self.count
            sample = self._msg
        self._sent = time.perf_counter()
        self._pub.publish(sample)

    def _on_reply(self, msg: WrenchStamped | bytes) -> None:
        stamp = self._wrench.decode(msg)[0] if self._wire else msg.header.stamp.nanosec
        if stamp != self.count or self.done:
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


def raw_pingpong(kind: str, rounds: int, separate: bool, wire: bool = False) -> dict:
    """Round trips/s of the raw exchange, echo in a child process or in this executor;
    with ``wire`` on raw subscriptions and serialized bytes."""
    pinger = Pinger(rounds, wire)
    with _exchange(kind, [pinger] if separate else [pinger, Echo(wire)],
                   _role('echo', wire) if separate else None) as (executor, child):
        pinger.cpu = lambda: _cpu(child)
        spin_while(executor, lambda: not pinger.done, _TIMEOUT)
        return pinger.figures()


def _role(name: str, wire: bool) -> str:
    return f'wire_{name}' if wire else name


def lockstep(kind: str, steps: int, separate: bool, wire: bool = False) -> dict:
    """Lockstep steps/s of SimulatorNode + ControllerNode (paper defaults, control period
    0.1 s; both on the wire path), the controller in a child process if ``separate``.

    Timed from the first completed step (after discovery) to the end of ``duration``.
    """
    if wire:
        raise ValueError('the nodes are on the wire path already: lockstep has no wire variant')
    simulator = SimulatorNode(parameter_overrides=[
        Parameter('duration', value=0.1 * steps), Parameter('control_period', value=0.1),
        Parameter('dt', value=0.1)])
    nodes = [simulator] if separate else [simulator, ControllerNode()]
    with _exchange(kind, nodes, 'controller' if separate else None) as (executor, child):
        spin_while(executor, lambda: simulator.steps < 1, _TIMEOUT)
        start, first, cpu = time.perf_counter(), simulator.steps, _cpu(child)
        executor.spin_until_future_complete(simulator.finished, timeout_sec=_TIMEOUT)
        elapsed, cpu = time.perf_counter() - start, _cpu(child) - cpu
        if not simulator.finished.done():
            raise TimeoutError('lockstep run did not finish')
        steps = simulator.steps - first
        return {'steps_per_s': steps / elapsed, 'cpu_us_per_step': 1e6 * cpu / steps,
                'missed_replies': simulator.missed_replies}


_ROLES = ('echo', 'controller', 'wire_echo')


def serve(role: str, kind: str) -> None:
    """Child process: the echo or the MSM controller, spun as the msm_ros mains spin."""
    runtime.init()
    harness.serve(ControllerNode() if role == 'controller' else Echo(role == 'wire_echo'),
                  kind)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--executor', choices=EXECUTORS, default='single')
    parser.add_argument('--rounds', type=int, default=2000,
                        help='round trips (and lockstep steps) per measurement')
    parser.add_argument('--trials', type=int, default=3, help='interleaved trials per run')
    parser.add_argument('--no-wire', action='store_true',
                        help='skip the ping-pong on bytes (msm_ros.nodes.wire)')
    parser.add_argument('--role', choices=_ROLES, help=argparse.SUPPRESS)
    args = parser.parse_args()
    isolate_dds()
    if args.role:
        serve(args.role, args.executor)
        return
    rclpy.init(args=['pingpong', '--ros-args', '--log-level', 'warn'])
    runs = {key: spec for key, spec in MEASUREMENTS.items() if not (args.no_wire and spec[2])}
    trials: list[dict] = []
    try:  # interleaved, so that a burst of load on the shared machine hits every variant
        for _ in range(args.trials):
            trial = {key: measure(args.executor, args.rounds, separate, wire)
                     for key, (measure, separate, wire) in runs.items()}
            trial.update({name: _rate(trial[top]) / _rate(trial[bottom])
                          for name, (top, bottom) in RATIOS.items()
                          if top in trial and bottom in trial})
            trials.append(trial)
    finally:
        rclpy.try_shutdown()
    result = {key: _median(trials, key) for key in trials[0]}
    print(f'executor {args.executor}, median of {args.trials} interleaved trials of '
          f'{args.rounds} rounds')
    for key, figures in result.items():
        if isinstance(figures, dict):
            print(f'{key:28s} {_rate(figures):6.0f}/s, CPU {_cpu_us(figures):4.0f} µs per '
                  'exchange (both sides)')
    for name, (top, bottom) in RATIOS.items():
        if name in result:
            print(f'{name:36s} {result[name]:.3f}  ({top} ÷ {bottom})')
    emit('pingpong', executor=args.executor, rounds=args.rounds, trials=args.trials, **result)


#: key → (measurement, across two processes, on the wire path)
MEASUREMENTS = {
    'raw_two_process': (raw_pingpong, True, False),
    'lockstep_two_process': (lockstep, True, False),
    'wire_two_process': (raw_pingpong, True, True),
    'raw_one_process': (raw_pingpong, False, False),
    'lockstep_graph': (lockstep, False, False),
    'wire_one_process': (raw_pingpong, False, True),
}
#: per-trial ratio → (numerator, denominator): like for like, the same process layout;
#: informative: msm_graph ÷ two-process ping-pong, and each loop ÷ the ping-pong on bytes
RATIOS = {
    'ratio_two_process': ('lockstep_two_process', 'raw_two_process'),
    'ratio_graph': ('lockstep_graph', 'raw_one_process'),
    'ratio_graph_vs_raw_two_process': ('lockstep_graph', 'raw_two_process'),
    'wire_ratio_pingpong_two_process': ('wire_two_process', 'raw_two_process'),
    'wire_ratio_pingpong_one_process': ('wire_one_process', 'raw_one_process'),
    'ratio_two_process_vs_wire': ('lockstep_two_process', 'wire_two_process'),
    'ratio_graph_vs_wire': ('lockstep_graph', 'wire_one_process'),
}


def _rate(figures: dict) -> float:
    return figures.get('steps_per_s', figures.get('round_trips_per_s'))


def _cpu_us(figures: dict) -> float:
    return figures.get('cpu_us_per_step', figures.get('cpu_us_per_trip'))


def _median(trials: list[dict], key: str):
    """Median over trials of a figure or of each figure of a dict (per-trial ratios kept)."""
    first = trials[0][key]
    if isinstance(first, dict):
        return {name: float(np.median([t[key][name] for t in trials])) for name in first}
    return float(np.median([t[key] for t in trials]))


if __name__ == '__main__':
    main()
