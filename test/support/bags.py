# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Recordings the tests write and can answer for themselves.

Random CDR payloads (rosbags' serializer) and bags of them, to check the reader against;
a subscription handle with queued messages (:class:`FakeHandle`) for the recorder; and the
paper's free rotation under the MSM torque integrated by scipy (eq. MPdotL) and
recorded as msm_logger would, to check msm_analyze against.
"""

from __future__ import annotations

from collections import deque
from dataclasses import fields
from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message
from scipy.integrate import solve_ivp

from msm_ros.bag.cdr import IMU_TYPE, WRENCH_TYPE
from msm_ros.bag.writer import BagWriter


def payloads(type_name: str, count: int, seed: int, frames: int = 20) -> list[bytes]:
    """``count`` random messages (rosbags' serializer), frame_ids of 0…frames-1 chars, every
    7th one big-endian: lengths and byte orders vary inside every chunk."""
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        header = T['std_msgs/msg/Header'](T['builtin_interfaces/msg/Time'](k, 1000 * k),
                                           'f' * int(rng.integers(0, frames)))
        v = [T['geometry_msgs/msg/Vector3'](*rng.normal(size=3)) for _ in range(4)]
        if type_name == IMU_TYPE:
            msg = T[IMU_TYPE](header, T['geometry_msgs/msg/Quaternion'](*rng.normal(size=4)),
                              rng.normal(size=9), v[0], rng.normal(size=9), v[1],
                              rng.normal(size=9))
        else:
            msg = T[WRENCH_TYPE](header, T['geometry_msgs/msg/Wrench'](v[2], v[3]))
        out.append(store.serialize_cdr(msg, type_name, little_endian=k % 7 != 3))
    return out


def write_bag(path: Path, topics: dict[str, tuple[str, list[bytes]]], chunk_size: int,
          compression: str = 'zstd') -> Path:
    """The topics' messages interleaved (message k of every topic at log time k ms)."""
    with BagWriter(path, chunk_size=chunk_size, compression=compression) as writer:
        channels = {topic: writer.add_channel(topic, type_name)
                    for topic, (type_name, _) in topics.items()}
        for k in range(max(len(data) for _, data in topics.values())):
            for topic, (_, data) in topics.items():
                if k < len(data):
                    writer.write(channels[topic], data[k], k * 1_000_000, k * 1_000_000)
    return path


def assert_same(series, expected) -> None:
    """Every column of ``series`` equals the one of ``expected``, bit for bit."""
    for column in fields(series):
        np.testing.assert_array_equal(getattr(series, column.name),
                                      getattr(expected, column.name), err_msg=column.name)


MOMENTS = np.array([10.0, 5.0, 1.0])  # the paper's I1 > I2 > I3
PERIOD = 0.1


def trajectory(momentum0, gain: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """eq. MPdotL integrated by scipy, sampled every PERIOD s: dL/dt = L×ω + g[ω²L − (ω·L)ω]."""
    def rhs(_, L):
        w = L / MOMENTS
        return np.cross(L, w) + gain * ((w @ w) * L - (w @ L) * w)
    t = np.arange(0.0, duration + PERIOD / 2, PERIOD)
    sol = solve_ivp(rhs, (0.0, t[-1]), momentum0, t_eval=t, method='DOP853', rtol=1e-12,
                    atol=1e-14)
    return t, sol.y.T


def write_recording(path: Path, t: np.ndarray, momentum: np.ndarray, gain: float) -> Path:
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import Imu
    omega = momentum / MOMENTS
    torque = gain * (np.sum(omega**2, 1)[:, None] * momentum
                     - np.sum(omega * momentum, 1)[:, None] * omega)
    imu, wrench = Imu(), WrenchStamped()
    imu.header.frame_id = wrench.header.frame_id = 'body'
    with BagWriter(path, compression='lz4') as writer:
        imu_channel = writer.add_channel('/imu', 'sensor_msgs/msg/Imu')
        wrench_channel = writer.add_channel('/wrench', 'geometry_msgs/msg/WrenchStamped')
        for k, ns in enumerate(np.round(t * 1e9).astype(np.int64).tolist()):
            for msg in (imu, wrench):
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = \
                omega[k].tolist()
            wrench.wrench.torque.x, wrench.wrench.torque.y, wrench.wrench.torque.z = \
                torque[k].tolist()
            writer.write(imu_channel, serialize_message(imu), ns, ns)
            writer.write(wrench_channel, serialize_message(wrench), ns, ns)
    return path


class FakeHandle:
    """A subscription handle with queued (data, info) pairs; counts how often it is held."""

    def __init__(self, *messages: tuple[bytes, dict[str, int]]) -> None:
        self.queue = deque(messages)
        self.held = 0
        self.taken_types: list[object] = []

    def __enter__(self) -> FakeHandle:
        self.held += 1
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def take_message(self, message_type, raw):
        assert raw is True  # the recorder writes the serialized bytes
        self.taken_types.append(message_type)
        return self.queue.popleft() if self.queue else None
