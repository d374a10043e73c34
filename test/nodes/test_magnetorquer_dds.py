# SPDX-License-Identifier: Apache-2.0
"""``msm_controller`` with ``actuation: magnetorquer`` through DDS: imu/mag and imu in,
magnetorquer/dipole (the IMU sample's stamp) and wrench = m × B_measured out; a NaN field
sample refused and counted, a stale field giving a zero dipole and an ERROR."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, MagneticField

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.physics.rigid_body import InertiaTensor
from support.diagnostics import first_status

pytestmark = pytest.mark.dds

OMEGA = (0.1, 0.02, 0.1)  # rad/s: paper case 1's ω(0)
FIELD = (2e-5, -1e-5, 3e-5)  # T
MS = 1_000_000
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class Sensors:
    """IMU and magnetometer driver, and the magnetorquer side, in the test process."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node('sensor_peer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.imu = self.node.create_publisher(Imu, 'imu', RELIABLE)
        self.mag = self.node.create_publisher(MagneticField, 'imu/mag', RELIABLE)
        self.dipoles: list[Vector3Stamped] = []
        self.wrenches: list[WrenchStamped] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.node.create_subscription(Vector3Stamped, 'magnetorquer/dipole',
                                      self.dipoles.append, RELIABLE)
        self.node.create_subscription(WrenchStamped, 'wrench', self.wrenches.append, RELIABLE)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append,
                                      10)

    def send(self, stamp_ns: int, field=FIELD, omega=OMEGA) -> None:
        if field is not None:
            mag = MagneticField()
            mag.header.stamp, mag.header.frame_id = stamp_from_ns(stamp_ns), 'body'
            mag.magnetic_field.x, mag.magnetic_field.y, mag.magnetic_field.z = field
            self.mag.publish(mag)
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp_from_ns(stamp_ns), 'body'
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = omega
        self.imu.publish(imu)

    def answer(self, stamp_ns: int, timeout: float = 1.0):
        def find():
            dipole = next((d for d in self.dipoles if stamp_to_ns(d.header.stamp) == stamp_ns),
                          None)
            wrench = next((w for w in self.wrenches if stamp_to_ns(w.header.stamp) == stamp_ns),
                          None)
            return None if dipole is None or wrench is None else (dipole, wrench)
        spin_until(self.executor, lambda: find() is not None, timeout)
        return find()

    def connect(self, stamp: int, timeout: float = 30.0):
        """Send until an answer holds a dipole: the field sample reached the controller.

        imu/mag and imu are two topics, so the first IMU sample may arrive before any field
        (a zero dipole, by design).
        """
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.send(stamp)
            found = self.answer(stamp, 0.3)
            if found is not None and np.any(vector(found[0].vector)):
                return stamp, found
            stamp += MS
        raise AssertionError('controller never answered with a dipole')

    def status(self, predicate, timeout: float = 10.0) -> dict[str, str]:
        return first_status(self.executor, self.diagnostics, predicate, timeout)


def vector(v) -> np.ndarray:
    return np.array((v.x, v.y, v.z))


def test_dipole_carries_the_imu_stamp_and_wrench_is_m_cross_b(context, processes):
    processes('msm_controller', '--ros-args', '-p', 'actuation:=magnetorquer', '-p',
              'imu_timeout:=30.0', '-p', 'diagnostics_period:=0.2')
    peer = Sensors(context)
    _, (dipole, wrench) = peer.connect(1000 * MS)
    m, tau = vector(dipole.vector), vector(wrench.wrench.torque)
    assert dipole.header.frame_id == 'body' and np.linalg.norm(m) > 1.0  # A·m²
    np.testing.assert_allclose(tau, np.cross(m, FIELD), rtol=1e-12)
    assert abs(tau @ OMEGA) <= 1e-12 * np.linalg.norm(tau) * np.linalg.norm(OMEGA)
    sigma = InertiaTensor.from_values([10.0, 5.0, 1.0])
    servo = MetriplecticLaw(sigma, 0.1).torque(np.array(OMEGA))
    line = np.cross(FIELD, OMEGA)  # the workless projection of the MSM torque
    np.testing.assert_allclose(tau, (servo @ line) / (line @ line) * line, rtol=1e-9)


def test_nan_field_is_counted_and_stale_field_gives_zero_dipole(context, processes):
    processes('msm_controller', '--ros-args', '-p', 'actuation:=magnetorquer', '-p',
              'imu_timeout:=1.0', '-p', 'diagnostics_period:=0.2')
    peer = Sensors(context)
    stamp, (good, _) = peer.connect(1000 * MS)
    peer.send(stamp + MS, field=(math.nan, 0.0, 1e-5))  # refused: the last good one is kept
    kept, _ = peer.answer(stamp + MS)
    np.testing.assert_allclose(vector(kept.vector), vector(good.vector), rtol=1e-3)
    status = peer.status(lambda v: v['rejected field_non_finite'] != '0')
    assert status['rejected field_non_finite'] == '1'
    stale, errors = stamp + 2 * MS, []
    peer.diagnostics.clear()
    for k in range(100):  # IMU at 10 Hz without a field sample: the field goes stale
        peer.send(stale + k * MS, field=None)
        spin_until(peer.executor, lambda: False, 0.1)
        errors += [s for a in peer.diagnostics for s in a.status
                   if s.level[0] == 2 and 'imu/mag' in s.message]
        peer.diagnostics.clear()
        if errors and k >= 15:
            break
    zero, wrench = peer.answer(stale + k * MS)
    assert not np.any(vector(zero.vector)) and not np.any(vector(wrench.wrench.torque))
    assert errors, 'no ERROR for the stale field'
    assert {kv.key: kv.value for kv in errors[0].values}['rejected field_stale'] != '0'
