"""IMU → wrench latency and CPU of the MSM controller against a raw rclpy echo, per IMU rate.

This process publishes sensor_msgs/Imu at a fixed rate (steady-clock timer, the QoS of the
simulator) and times every WrenchStamped that comes back with the same stamp. The far end is
either a raw echo (``pingpong.py --role echo``: copies the stamp, nothing else) or the
installed ``msm_controller``; both spin the same EventsExecutor (msm_ros.nodes.runtime).
The far end's CPU comes from /proc/<pid>/stat over the measured window, so the raw echo's
CPU is what rclpy alone costs at that rate.

    python benchmarks/latency.py [--rates 200 1000 2000] [--seconds 5]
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

from harness import BIN, cpu_seconds, emit, isolate_dds, make_executor, percentiles, spawn, \
    spin_while, stop
from msm_ros.nodes.simulator import RELIABLE

_PINGPONG = str(Path(__file__).with_name('pingpong.py'))
_TOPICS = {'raw': ('ping_imu', 'ping_wrench'), 'controller': ('imu', 'wrench')}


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
    argv = (sys.executable, _PINGPONG, '--role', 'echo', '--executor', 'events') \
        if target == 'raw' else (str(BIN / 'msm_controller'),)
    executor = make_executor('events')
    source = Source(rate, imu_topic, wrench_topic)
    executor.add_node(source)
    child = spawn(*argv)
    try:
        spin_while(executor, lambda: not source.replied, 60.0)
        spin_until = time.monotonic() + 0.5  # settle after discovery
        spin_while(executor, lambda: time.monotonic() < spin_until, 5.0)
        cpu0, wall0 = cpu_seconds(child.pid), time.monotonic()
        source.recording = True
        spin_while(executor, lambda: time.monotonic() < wall0 + seconds, seconds + 10.0)
        source.recording = False
        cpu = (cpu_seconds(child.pid) - cpu0) / (time.monotonic() - wall0)
        sent_total = len(source.latencies) + len(source.sent)
        spin_until = time.monotonic() + 0.2  # late replies of the last samples
        spin_while(executor, lambda: time.monotonic() < spin_until, 5.0)
        return {'rate_hz': rate, 'cpu_core_fraction': cpu,
                'replies': len(source.latencies), 'samples': sent_total,
                **percentiles(source.latencies)}
    finally:
        stop(child)
        executor.remove_node(source)
        source.destroy_node()
        executor.shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rates', type=float, nargs='+', default=[200.0, 1000.0, 2000.0])
    parser.add_argument('--seconds', type=float, default=5.0)
    args = parser.parse_args()
    isolate_dds()
    rclpy.init(args=['latency', '--ros-args', '--log-level', 'warn'])
    rows = []
    try:
        for rate in args.rates:
            for target in ('raw', 'controller'):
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
    if ('raw', 1000.0) in by and ('controller', 1000.0) in by:
        raw, ctl = by[('raw', 1000.0)], by[('controller', 1000.0)]
        figures = {'p99_ratio_1khz': ctl['p99_ms'] / raw['p99_ms'],
                   'controller_cpu_1khz': ctl['cpu_core_fraction'],
                   'raw_cpu_1khz': raw['cpu_core_fraction']}
        print(f'1 kHz: controller p99 ÷ raw echo p99 = {figures["p99_ratio_1khz"]:.2f}; '
              f'controller CPU {100 * ctl["cpu_core_fraction"]:.1f}% '
              f'(rclpy echo alone {100 * raw["cpu_core_fraction"]:.1f}%)')
    emit('latency', rows=rows, **figures)


if __name__ == '__main__':
    main()
