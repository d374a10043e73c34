# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""µs per message of the wire codecs (msm_ros.nodes.wire) against rclpy's serialization.

What a lockstep step converts: the controller decodes one Imu and encodes one
WrenchStamped, the simulator decodes the wrench and encodes the Imu (and a Clock when
``/clock`` has a subscriber). Baseline, in the same process: rclpy's
``deserialize_message`` (what a subscription does on take, building the message objects)
and ``serialize_message`` of a preallocated message (what ``publish`` does with an object).
Best of 5 repeats of 20,000 calls each, no DDS involved.

    python benchmarks/wire_codec.py [--calls 20000]
"""

from __future__ import annotations

import argparse
import timeit

from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from harness import emit
from msm_ros.nodes.wire import ImuDecoder, ImuEncoder, WrenchDecoder, WrenchEncoder, encode_clock

_STAMP = 123 * 1_000_000_000 + 456


def _messages() -> tuple[Imu, WrenchStamped, Clock]:
    imu = Imu()
    imu.header.frame_id = 'body'
    imu.header.stamp.sec, imu.header.stamp.nanosec = divmod(_STAMP, 1_000_000_000)
    imu.orientation.w = 1.0
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = 0.1, 0.02, 0.1
    imu.linear_acceleration_covariance[0] = -1.0
    wrench = WrenchStamped()
    wrench.header = imu.header
    wrench.wrench.torque.x = 1e-3
    clock = Clock()
    clock.clock = imu.header.stamp
    return imu, wrench, clock


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--calls', type=int, default=20_000)
    args = parser.parse_args()
    imu, wrench, clock = _messages()
    imu_raw, wrench_raw = serialize_message(imu), serialize_message(wrench)
    imu_decoder, wrench_decoder = ImuDecoder(), WrenchDecoder()
    imu_encoder = ImuEncoder('body', linear_acceleration_covariance=(-1.0,) + (0.0,) * 8)
    wrench_encoder = WrenchEncoder('body')
    q, w = (0.0, 0.0, 0.0, 1.0), (0.1, 0.02, 0.1)
    pairs = {  # figure → (the wire codec, rclpy's path)
        'decode_imu': (lambda: imu_decoder.decode(imu_raw),
                       lambda: deserialize_message(imu_raw, Imu)),
        'decode_wrench': (lambda: wrench_decoder.decode(wrench_raw),
                          lambda: deserialize_message(wrench_raw, WrenchStamped)),
        'encode_imu': (lambda: imu_encoder.encode(_STAMP, q, w), lambda: serialize_message(imu)),
        'encode_wrench': (lambda: wrench_encoder.encode(_STAMP, 1e-3, 0.0, 0.0),
                          lambda: serialize_message(wrench)),
        'encode_clock': (lambda: encode_clock(_STAMP), lambda: serialize_message(clock)),
    }
    figures = {}
    for name, (wire, rclpy_path) in pairs.items():
        us = [1e6 * min(timeit.repeat(f, number=args.calls, repeat=5)) / args.calls
              for f in (wire, rclpy_path)]
        figures[name] = {'wire_us': us[0], 'rclpy_us': us[1], 'ratio': us[0] / us[1]}
        print(f'{name:14s} wire {us[0]:6.2f} µs, rclpy {us[1]:6.2f} µs ({us[1] / us[0]:.0f}×)')
    per_step = {k: sum(figures[n][k] for n in ('decode_imu', 'decode_wrench', 'encode_imu',
                                               'encode_wrench')) for k in ('wire_us', 'rclpy_us')}
    figures['lockstep_step'] = {**per_step, 'ratio': per_step['wire_us'] / per_step['rclpy_us']}
    emit('wire_codec', calls=args.calls, **figures)


if __name__ == '__main__':
    main()
