# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""IMU → wrench latency and CPU of the MSM controller against a raw rclpy echo, per IMU rate.

This process publishes sensor_msgs/Imu at a fixed rate (steady-clock timer, the QoS of the
simulator) and times every WrenchStamped that comes back with the same stamp. The far end is
either the raw rclpy echo (``raw``: ``pingpong.py --role echo``, copies the stamp into a
preallocated message, nothing else), the installed ``msm_controller`` (which takes the Imu
raw and publishes the wrench as bytes, msm_ros.nodes.wire), or the echo on bytes
(``wire_echo``: decodes the stamp, publishes encoded bytes; a stricter, informative
baseline); all spin the same EventsExecutor (msm_ros.nodes.runtime). The far end's CPU
comes from /proc/<pid>/stat over the measured window, so an echo's CPU is what rclpy alone
costs at that rate; the target compares the controller with the raw echo of the same run.

    python benchmarks/latency.py [--rates 200 1000 2000] [--seconds 5]
                                 [--targets raw controller wire_echo]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu

import harness
from msm_ros.nodes.simulator import RELIABLE

_PINGPONG = str(Path(__file__).with_name('pingpong.py'))
_TOPICS = {'raw': ('ping_imu', 'ping_wrench'), 'controller': ('imu', 'wrench'),
           'wire_echo': ('ping_imu', 'ping_wrench')}
_FAR_END = {'raw': (sys.executable, _PINGPONG, '--role', 'echo', '--executor', 'events'),
            'controller': (str(harness.BIN / 'msm_controller'),),
            'wire_echo': (sys.executable, _PINGPONG, '--role', 'wire_echo', '--executor',
                          'events')}


class Source(Node):
    """Publishes Imu at ``rate`` Hz; after the first reply records each sample's latency."""

    def __init__(self, rate: float, imu_topic: str, wrench_topic: str) -> None:
        super().__init__('imu_source')
        self._msg = Imu()
        self._msg.header.frame_id = 'body'
        self._msg.angular_velocity.x, self._msg.angular_velocity.y = 0.1, 0.02
        self._msg.angular_velocity.z = 0.1
        self._msg.orientation.w = 1.0
        self._pub = self.create_publisher(Imu, imu_topic, RELIABLE)
        self.create_subscription(WrenchStamped, wrench_topic, self._on_wrench, RELIABLE)
        self.sent: dict[tuple[int, int], float] = {}
        self.latencies: list[float] = []
        self.recording = False
        self.replied = False
        self._count = 0
        self.create_timer(1.0 / rate, self._publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _publish(self) -> None:
        self._count += 1
        stamp = self._msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(self._count * 1_000_000, 1_000_000_000)
        if self.recording:
            self.sent[(stamp.sec, stamp.nanosec)] = time.perf_counter()
        self._pub.publish(self._msg)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        now = time.perf_counter()
        self.replied = True
        sent = self.sent.pop((msg.header.stamp.sec, msg.header.stamp.nanosec), None)
        if sent is not None:
            self.latencies.append(now - sent)


def measure(target: str, rate: float, seconds: float) -> dict:
    imu_topic, wrench_topic = _TOPICS[target]
    argv = _FAR_END[target]
    executor = harness.make_executor('events')
    source = Source(rate, imu_topic, wrench_topic)
    executor.add_node(source)
    child = harness.spawn(*argv)
    try:
        harness.spin_while(executor, lambda: not source.replied, 60.0)
        spin_until = time.monotonic() + 0.5  # settle after discovery
        harness.spin_while(executor, lambda: time.monotonic() < spin_until, 5.0)
        cpu0, wall0 = harness.cpu_seconds(child.pid), time.monotonic()
        source.recording = True
        harness.spin_while(executor, lambda: time.monotonic() < wall0 + seconds, seconds + 10.0)
        source.recording = False
        cpu = (harness.cpu_seconds(child.pid) - cpu0) / (time.monotonic() - wall0)
        sent_total = len(source.latencies) + len(source.sent)
        spin_until = time.monotonic() + 0.2  # late replies of the last samples
        harness.spin_while(executor, lambda: time.monotonic() < spin_until, 5.0)
        return {'rate_hz': rate, 'cpu_core_fraction': cpu,
                'replies': len(source.latencies), 'samples': sent_total,
                **harness.percentiles(source.latencies)}
    finally:
        harness.stop(child)
        executor.remove_node(source)
        source.destroy_node()
        executor.shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rates', type=float, nargs='+', default=[200.0, 1000.0, 2000.0])
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--targets', nargs='+', choices=tuple(_TOPICS), default=list(_TOPICS),
                        help='far ends, measured in this order at each rate')
    args = parser.parse_args()
    harness.isolate_dds()
    rclpy.init(args=['latency', '--ros-args', '--log-level', 'warn'])
    rows = []
    try:
        for rate in args.rates:
            for target in args.targets:
                row = {'target': target, **measure(target, rate, args.seconds)}
                rows.append(row)
                print(f'{target:10s} {rate:6.0f} Hz: latency p50 {row["p50_ms"]:.3f} ms, '
                      f'p99 {row["p99_ms"]:.3f} ms, max {row["max_ms"]:.3f} ms; '
                      f'CPU {100 * row["cpu_core_fraction"]:.1f}% of a core; '
                      f'{row["replies"]}/{row["samples"]} replies', flush=True)
    finally:
        rclpy.try_shutdown()
    by = {(r['target'], r['rate_hz']): r for r in rows}
    figures = {}
    for rate in args.rates:  # like for like: each far end against the echo of this run
        raw = by.get(('raw', rate))
        for target in ('controller', 'wire_echo'):
            far = by.get((target, rate))
            if raw is None or far is None:
                continue
            name = f'{target}_{rate:g}hz'
            figures[f'{name}_p99_ratio'] = far['p99_ms'] / raw['p99_ms']
            figures[f'{name}_cpu_ratio'] = far['cpu_core_fraction'] / raw['cpu_core_fraction']
            print(f'{rate:g} Hz: {target} ÷ raw echo: p99 {figures[f"{name}_p99_ratio"]:.2f}, '
                  f'CPU {figures[f"{name}_cpu_ratio"]:.2f} '
                  f'({100 * far["cpu_core_fraction"]:.1f}% vs {100 * raw["cpu_core_fraction"]:.1f}%'
                  ' of a core)')
    harness.emit('latency', rows=rows, **figures)


if __name__ == '__main__':
    main()
