# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The fastest rate one rclpy publisher sustains for sensor_msgs/Imu (the logger's baseline).

A tight loop publishes a preallocated Imu (reliable, keep last 1000) for ``--seconds``; a
child process subscribes (reliable) and counts. Printed: messages/s published and received.

    python benchmarks/publisher_rate.py [--seconds 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

from harness import emit, isolate_dds, spawn, stop
from msm_ros.nodes import runtime

_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def count(path: Path) -> None:
    """Child: count Imu messages on ``rate_imu`` until terminated, then write the count."""
    runtime.init()
    node = Node('imu_counter')
    received = [0]
    node.create_subscription(Imu, 'rate_imu', lambda _: received.__setitem__(0, received[0] + 1),
                             _QOS)
    executor = runtime.make_executor(events=True)  # as the msm_ros executables spin
    executor.add_node(node)
    try:
        runtime.spin(executor)  # until SIGTERM from the parent
    finally:
        path.write_text(str(received[0]))
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=3.0)
    parser.add_argument('--count-into', type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    isolate_dds()
    if args.count_into:
        count(args.count_into)
        return
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / 'count'
        child = spawn(sys.executable, __file__, '--count-into', str(result))
        rclpy.init(args=['publisher_rate', '--ros-args', '--log-level', 'warn'])
        node = Node('imu_flood')
        pub = node.create_publisher(Imu, 'rate_imu', _QOS)
        msg = Imu()
        msg.header.frame_id = 'body'
        try:
            deadline = time.monotonic() + 30.0
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)  # let the reader's side of discovery settle
            sent, start = 0, time.perf_counter()
            end = start + args.seconds
            while time.perf_counter() < end:
                for _ in range(100):
                    msg.header.stamp.nanosec = sent % 1_000_000_000
                    pub.publish(msg)
                    sent += 1
            elapsed = time.perf_counter() - start
            time.sleep(0.5)
        finally:
            stop(child)
            node.destroy_node()
            rclpy.try_shutdown()
        received = int(result.read_text()) if result.exists() else 0
    print(f'publisher: {sent / elapsed:.0f} Imu msgs/s published, {received / elapsed:.0f}/s '
          f'received by one reliable subscriber ({received}/{sent})')
    emit('publisher_rate', published_per_s=sent / elapsed, received_per_s=received / elapsed,
         sent=sent, received=received)


if __name__ == '__main__':
    main()
