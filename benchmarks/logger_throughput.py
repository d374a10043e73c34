# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: sustained sensor_msgs/Imu messages/s that msm_logger records with zero loss.

One run: the publisher (a child process, pre-serialized messages with the sequence number
in header.stamp) first measures its own maximum rate for ``--probe`` s with the logger
recording, then publishes at ``--rate`` msgs/s (default: the larger of 20,000 and 0.82× that
maximum) for ``--duration`` s. The logger (``msm_logger``, a separate process) is stopped
with SIGINT; the file is decoded with :mod:`msm_ros.bag.cdr` and the loss is counted by
sequence number. Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

_PROBE_BASE = 1 << 40  # sequence numbers of the probe phase start here
#: Reliable keep-last history of the publisher.
PUBLISHER_DEPTH = 5000


def publish(rate: float, duration: float, probe: float, out: Path,
            topics: tuple[str, ...] = ('imu',)) -> None:
    """Child process: probe the maximum rate, then publish at ``rate`` for ``duration`` s,
    message ``seq`` on ``topics[seq % len(topics)]`` (the total rate is ``rate``)."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    rclpy.init()
    node = rclpy.create_node('throughput_publisher')
    qos = QoSProfile(depth=PUBLISHER_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [node.create_publisher(Imu, topic, qos) for topic in topics]
    msg = Imu()
    msg.header.frame_id = 'body'
    data = bytearray(serialize_message(msg))
    while any(pub.get_subscription_count() == 0 for pub in pubs):
        time.sleep(0.05)
    time.sleep(1.0)

    def send(seq: int) -> None:
        data[4:8] = (seq // 1_000_000_000).to_bytes(4, 'little')  # header.stamp.sec
        data[8:12] = (seq % 1_000_000_000).to_bytes(4, 'little')  # header.stamp.nanosec
        pubs[seq % len(pubs)].publish(bytes(data))

    seq, start = _PROBE_BASE, time.perf_counter()
    while time.perf_counter() - start < probe:
        send(seq)
        seq += 1
    max_rate = (seq - _PROBE_BASE) / max(time.perf_counter() - start, 1e-9)
    rate = rate or max(20_000.0, 0.82 * max_rate)  # a margin over the 0.8× target
    time.sleep(1.0)
    # Paced like a driver, not a spin loop: every millisecond send what is due, then sleep,
    # so the publisher leaves the logger's process (and its DDS threads) the other core.
    count, start, seq = int(rate * duration), time.perf_counter(), 0
    while seq < count:
        due = min(count, int((time.perf_counter() - start) * rate) + 1)
        while seq < due:
            send(seq)
            seq += 1
        last = time.perf_counter()
        time.sleep(0.001)
    elapsed = (last - start) * count / (count - 1)  # the pace up to the last message sent
    time.sleep(2.0)
    out.write_text(json.dumps({'publisher_max_rate': max_rate, 'rate': rate, 'sent': count,
                               'achieved_rate': count / elapsed, 'publish_s': elapsed}))
    node.destroy_node()
    rclpy.try_shutdown()


def record(rate: float, duration: float, probe: float, topics: tuple[str, ...] = ('imu',)
           ) -> dict:
    """Run ``msm_logger`` on ``topics`` against the publisher child; the publisher's figures
    plus ``recorded`` (distinct sequence numbers in the bag, over all topics), ``lost``,
    ``duplicates`` and ``logger_cpu_s`` (the logger's CPU while the publisher ran)."""
    from harness import cpu_seconds
    from msm_ros.bag.reader import read_bag

    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(102, 200)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    names = ['/' + topic for topic in topics]
    with tempfile.TemporaryDirectory() as tmp:
        bag, result = Path(tmp) / 'throughput.mcap', Path(tmp) / 'publisher.json'
        logger = subprocess.Popen([str(Path(sys.executable).parent / 'msm_logger'), '--ros-args',
                                   '-p', f'output:={bag}', '-p', f'topics:=[{",".join(names)}]'],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(1.0)  # the logger's start-up is not part of its recording cost
        cpu = cpu_seconds(logger.pid)
        subprocess.run([sys.executable, __file__, '--child', str(result), '--rate',
                        str(rate), '--duration', str(duration), '--probe', str(probe),
                        '--topics', *topics], check=True)
        cpu = cpu_seconds(logger.pid) - cpu
        logger.send_signal(signal.SIGINT)
        logger.wait(timeout=60)
        published = json.loads(result.read_text())
        recording = read_bag(bag)
        seq = np.concatenate([recording.imu(name).stamp_ns for name in names
                              if name in recording.topics] or [np.empty(0, np.int64)])
    sustained = seq[seq < _PROBE_BASE]
    received = np.unique(sustained).size
    return {**published, 'recorded': received, 'lost': published['sent'] - received,
            'duplicates': int(sustained.size - received), 'logger_cpu_s': cpu}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--rate', type=float, default=0.0, help='msgs/s; 0 = auto')
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--probe', type=float, default=3.0)
    parser.add_argument('--topics', nargs='+', default=['imu'], help=argparse.SUPPRESS)
    parser.add_argument('--child', type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return publish(args.rate, args.duration, args.probe, args.child, tuple(args.topics))
    run = record(args.rate, args.duration, args.probe)
    lost = run['lost']
    print(json.dumps({
        'benchmark': 'logger_throughput', 'rate_msgs_per_s': round(run['achieved_rate']),
        'requested_rate': round(run['rate']), 'duration_s': args.duration,
        'sent': run['sent'], 'recorded': run['recorded'], 'lost': lost,
        'duplicates': run['duplicates'],
        'publisher_max_rate': round(run['publisher_max_rate']),
        'ratio_to_publisher_max': round(run['achieved_rate'] / run['publisher_max_rate'], 3),
        'pass': lost == 0 and run['achieved_rate'] >= 20_000
        and run['achieved_rate'] >= 0.8 * run['publisher_max_rate']}))


if __name__ == '__main__':
    main()
