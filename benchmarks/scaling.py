# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: how the cost grows with bag length and with the number of logged topics.

Bag length: Imu-only bags of 10⁴ … ``--max`` messages, written with
:class:`msm_ros.bag.writer.BagWriter` from pre-serialized messages (distinct stamps at
1 kHz, a slowly turning ω), then read, decoded and analysed as ``msm_analyze`` does
(:func:`~msm_ros.bag.reader.read_bag`, :meth:`Bag.imu`,
:func:`~msm_ros.analysis.metrics.time_series`,
:func:`~msm_ros.analysis.metrics.analyze`; no CSV, no plots) in a fresh process each, which
reports its wall time per stage (``read_bag`` decodes as it reads, so ``decode_s`` is
≈ 0), its RSS once the bag is read and decoded, and its peak RSS. Topics: ``msm_logger``
recording 1, 4 and 16 Imu topics at ``--total-rate`` msgs/s in all
(:func:`logger_throughput.record`): messages recorded, lost, and the logger's CPU. One JSON
line per figure, then a ``RESULT`` line.

    python benchmarks/scaling.py [--max 1000000] [--topics 1 4 16] [--total-rate 10000]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from harness import emit

#: Analysis parameters of the synthetic bags: the paper's σ and gain.
INERTIA, GAIN = (10.0, 5.0, 1.0), 0.1
_DISTINCT = 1024  # distinct ω samples, repeated; each message gets its own stamp


def write_bag(path: Path, count: int) -> float:
    """An Imu-only bag of ``count`` messages at 1 kHz; returns the seconds it took."""
    import numpy as np
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    from msm_ros.bag.cdr import IMU_TYPE
    from msm_ros.bag.writer import BagWriter

    templates = []
    for k in range(_DISTINCT):
        msg = Imu()
        msg.header.frame_id = 'body'
        angle = 2 * np.pi * k / _DISTINCT
        w = msg.angular_velocity
        w.x, w.y, w.z = 0.1, 0.02 * np.cos(angle), 0.1 * np.sin(angle)
        templates.append(bytearray(serialize_message(msg)))
    start = time.perf_counter()
    with BagWriter(path) as writer:
        channel = writer.add_channel('/imu', IMU_TYPE)
        write = writer.write
        for seq in range(count):
            data = templates[seq % _DISTINCT]
            stamp = seq * 1_000_000  # 1 kHz
            data[4:8] = (stamp // 1_000_000_000).to_bytes(4, 'little')
            data[8:12] = (stamp % 1_000_000_000).to_bytes(4, 'little')
            write(channel, bytes(data), stamp, stamp)
    return time.perf_counter() - start


def analyse(path: Path) -> dict:
    """Child process: msm_analyze's read → decode → time series → analysis, timed."""
    from msm_ros.analysis.metrics import analyze, time_series
    from msm_ros.bag.reader import read_bag
    from msm_ros.law.metriplectic import MetriplecticLaw
    from msm_ros.physics.rigid_body import InertiaTensor

    inertia = InertiaTensor.from_values(list(INERTIA))
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    bag = read_bag(path, topics=['/imu', '/wrench'])
    t1 = time.perf_counter()
    imu = bag.imu()
    t2 = time.perf_counter()
    rss_read = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    result = analyze(time_series(imu, None, inertia), MetriplecticLaw(inertia, GAIN))
    t3 = time.perf_counter()
    return {'samples': result.samples, 'read_s': t1 - t0, 'decode_s': t2 - t1,
            'analysis_s': t3 - t2, 'total_s': t3 - t0,
            'baseline_rss_mib': rss_before / 1024, 'read_rss_mib': rss_read / 1024,
            'peak_rss_mib': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def bag_length(count: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f'imu_{count}.mcap'
        written = write_bag(path, count)
        size = path.stat().st_size
        proc = subprocess.run([sys.executable, __file__, '--analyse', str(path)],
                              capture_output=True, text=True, check=True)
    figures = json.loads(proc.stdout.splitlines()[-1])
    return {'figure': 'bag_length', 'messages': count, 'file_mib': size / 2**20,
            'write_s': written, **figures,
            'us_per_message': 1e6 * figures['total_s'] / count,
            'bytes_per_message_rss': (figures['peak_rss_mib'] - figures['baseline_rss_mib'])
            * 2**20 / count,
            'bytes_per_message_read_rss': (figures['read_rss_mib']
                                           - figures['baseline_rss_mib']) * 2**20 / count}


def logged_topics(topics: int, total_rate: float, duration: float) -> dict:
    from logger_throughput import record
    names = tuple(f'imu_{k}' for k in range(topics))
    run = record(total_rate, duration, 0.0, names)
    return {'figure': 'logged_topics', 'topics': topics, 'total_rate': total_rate,
            'achieved_rate': run['achieved_rate'], 'duration_s': duration,
            'sent': run['sent'], 'recorded': run['recorded'], 'lost': run['lost'],
            'duplicates': run['duplicates'],
            'logger_cpu_percent': 100 * run['logger_cpu_s'] / run['publish_s'],
            'logger_cpu_us_per_message': 1e6 * run['logger_cpu_s'] / run['sent']}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--max', type=int, default=1_000_000,
                        help='longest bag, messages (10⁷: ≈ 3 GB of RAM, ≈ 2.5 min)')
    parser.add_argument('--topics', type=int, nargs='*', default=[1, 4, 16])
    parser.add_argument('--total-rate', type=float, default=10_000.0)
    parser.add_argument('--duration', type=float, default=10.0)
    parser.add_argument('--analyse', type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.analyse:
        print(json.dumps(analyse(args.analyse)))
        return
    lengths, topics = [], []
    count = 10_000
    while count <= args.max:
        lengths.append(bag_length(count))
        print(json.dumps(lengths[-1]), flush=True)
        count *= 10
    for n in args.topics:
        topics.append(logged_topics(n, args.total_rate, args.duration))
        print(json.dumps(topics[-1]), flush=True)
    emit('scaling', bag_length=lengths, logged_topics=topics)


if __name__ == '__main__':
    main()
