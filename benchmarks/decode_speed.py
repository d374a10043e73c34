# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: vectorized Imu decoding (msm_ros.bag.cdr) vs mcap_ros2's per-message decoder.

One run over the same 10⁶ serialized sensor_msgs/Imu messages (varying frame_id lengths,
so the layout varies): both decoders get the payloads in memory, and both must produce the
angular velocities. Prints one JSON line with both rates and the speed-up (target ≥ 10×).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from msm_ros.bag.cdr import IMU_TYPE, decode_imu
from msm_ros.bag.schema import schema_text


def payloads(count: int) -> list[bytes]:
    distinct = []
    for k in range(64):  # 64 distinct messages, frame_id length 0…7, repeated
        msg = Imu()
        msg.header.frame_id = 'b' * (k % 8)
        msg.header.stamp.sec = k
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = (
            float(k), -float(k), 0.5 * k)
        distinct.append(serialize_message(msg))
    return [distinct[k % 64] for k in range(count)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--count', type=int, default=1_000_000)
    count = parser.parse_args().count
    data = payloads(count)
    schema = Schema(id=1, name=IMU_TYPE, encoding='ros2msg',
                    data=schema_text(IMU_TYPE).encode())
    decoder = DecoderFactory().decoder_for('cdr', schema)

    start = time.perf_counter()
    series = decode_imu(data)
    vectorized = time.perf_counter() - start

    start = time.perf_counter()
    omega = np.empty((count, 3))
    for k, raw in enumerate(data):
        w = decoder(raw).angular_velocity
        omega[k] = (w.x, w.y, w.z)
    per_message = time.perf_counter() - start

    assert np.array_equal(series.angular_velocity, omega)
    print(json.dumps({
        'benchmark': 'decode_speed', 'messages': count,
        'vectorized_msgs_per_s': round(count / vectorized),
        'mcap_ros2_msgs_per_s': round(count / per_message),
        'speedup': round(per_message / vectorized, 1),
        'pass': per_message / vectorized >= 10.0}))


if __name__ == '__main__':
    main()
