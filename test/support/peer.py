# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The IMU driver and actuator side of a running ``msm_controller``, in the test process."""

from __future__ import annotations

import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu

from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from support.diagnostics import first_status

OMEGA = (0.3, -0.2, 0.5)  # rad/s; its MSM torque at gain 0.1 is 0.060 N·m
MS = 1_000_000


class Peer:
    """The IMU driver and actuator side of the controller, in the test process."""

    def __init__(self, context, imu_qos=qos_profile_sensor_data) -> None:
        self.node = rclpy.create_node('imu_peer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.imu = self.node.create_publisher(Imu, 'imu', imu_qos)
        self.wrenches: list[WrenchStamped] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.node.create_subscription(WrenchStamped, 'wrench', self.wrenches.append,
                                      QoSProfile(depth=100,
                                                 reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append,
                                      10)

    def send(self, stamp_ns: int, omega=OMEGA, frame_id: str = 'body') -> None:
        msg = Imu()
        msg.header.stamp = stamp_from_ns(stamp_ns)
        msg.header.frame_id = frame_id
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = omega
        self.imu.publish(msg)

    def answer(self, stamp_ns: int, timeout: float = 1.0) -> WrenchStamped | None:
        spin_until(self.executor, lambda: self.find(stamp_ns) is not None, timeout)
        return self.find(stamp_ns)

    def find(self, stamp_ns: int) -> WrenchStamped | None:
        return next((w for w in self.wrenches if stamp_to_ns(w.header.stamp) == stamp_ns), None)

    def connect(self, first_stamp: int, omega=OMEGA, timeout: float = 30.0) -> WrenchStamped:
        """Send fresh samples until one is answered (discovery takes a while)."""
        deadline = time.monotonic() + timeout
        stamp = first_stamp
        while time.monotonic() < deadline:
            self.send(stamp, omega)
            if (wrench := self.answer(stamp, 0.3)) is not None:
                return wrench
            stamp += MS
        raise AssertionError('controller never answered')

    def status(self, predicate, timeout: float = 10.0) -> dict[str, str]:
        """Values of the first diagnostics status (after now) that satisfies ``predicate``."""
        return first_status(self.executor, self.diagnostics, predicate, timeout)


def torque(wrench: WrenchStamped) -> np.ndarray:
    t = wrench.wrench.torque
    return np.array((t.x, t.y, t.z))


def start_controller(processes, *params: str):
    return processes('msm_controller', '--ros-args', '-p', 'diagnostics_period:=0.2',
                     *[arg for p in params for arg in ('-p', p)])


#: s to wait for a service's reply before asking again.
REPLY_S = 3.0


def reply(executor, client, request, *, tries: int = 1):
    """The reply of ``client`` to ``request``; None after ``tries`` waits of :data:`REPLY_S`.

    A reply can be lost while the server's reply writer is still matching the client (a DDS
    race of the first calls after ``wait_for_service``): pass ``tries`` > 1 only for an
    idempotent request, which is then sent again.
    """
    for _ in range(tries):
        future = client.call_async(request)
        if spin_until(executor, future.done, REPLY_S):
            return future.result()
        client.remove_pending_request(future)
    return None
