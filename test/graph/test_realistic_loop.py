# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The closed loop with the simulator acting like a real IMU and actuator."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu

from msm_ros.errors import ConfigError
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import RELIABLE, SimulatorNode
from msm_ros.servo.core import WatchdogState

pytestmark = pytest.mark.dds

# sensor → body: 120° about (1, 1, 1), an IMU mounted with its axes cyclically swapped
MOUNT = Rotation.from_quat([0.5, 0.5, 0.5, 0.5])
NOISE, BIAS = 0.002, [0.01, -0.02, 0.015]  # rad/s


def _params(values: dict) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def _run(context, simulator: dict, controller: dict, wall_timeout: float = 120.0):
    sim = SimulatorNode(context=context, parameter_overrides=_params(simulator))
    ctrl = ControllerNode(context=context, parameter_overrides=_params(controller))
    executor = SingleThreadedExecutor(context=context)
    for node in (sim, ctrl):
        executor.add_node(node)
    try:
        executor.spin_until_future_complete(sim.finished, timeout_sec=wall_timeout)
        assert sim.finished.done(), 'simulation did not finish'
        return sim, ctrl
    finally:
        executor.shutdown()
        sim.destroy_node()
        ctrl.destroy_node()


@pytest.mark.parametrize('told_the_rotation', [True, False])
def test_rotated_noisy_imu_aligns_only_with_mounting_parameter(
        context, told_the_rotation: bool) -> None:
    quat = MOUNT.as_quat().tolist()
    sim, ctrl = _run(context, {
        'initial_angular_momentum': [1.0, 0.1, 0.1], 'duration': 50.0, 'imu_frame_id': 'imu',
        'sensor_to_body': quat, 'gyro_noise_std': NOISE, 'gyro_bias': BIAS,
        'gyro_quantization': 1e-4, 'seed': 7,
    }, {
        'gain': 1.0, 'imu_frame_id': 'imu', 'gyro_bias': BIAS,
        'sensor_to_body': quat if told_the_rotation else [0.0, 0.0, 0.0, 1.0],
    })
    summary = sim.summary(ctrl.params['gain'])
    assert sim.steps == 500 and sim.missed_replies == 0 and not ctrl.core.guard.counts
    # The controller aligns the *measured* L̂ = σ R(ω̃ − b); noise n turns ω̂ by about
    # |n_⊥|/|ω| = √2 σ_n/|ω| per sample (1.6° at |ω| ≈ 0.1 rad/s), and the 500-step
    # transient leaves a fraction of a degree: twice the per-sample error is the bound.
    omega = np.linalg.norm(sim.plant.angular_velocity)
    tolerance = 2.0 * math.degrees(math.sqrt(2.0) * NOISE / omega)
    if told_the_rotation:
        assert summary.alignment_deg < tolerance
        assert abs(summary.relative_energy_drift) < 1e-2
    else:
        assert summary.alignment_deg > tolerance


def test_realtime_imu_with_dropouts_latency_and_lagging_actuator(context) -> None:
    sim, ctrl = _run(context, {
        'mode': 'realtime', 'imu_rate': 200.0, 'real_time_factor': 1.0, 'duration': 1.5,
        'dropout_probability': 0.2, 'latency': 0.02, 'gyro_noise_std': NOISE,
        'actuator_torque_limit': 0.05, 'actuator_time_constant': 0.05,
        'viscous_friction': 1e-3, 'initial_angular_momentum': [1.0, 0.5, 0.5],
    }, {'lowpass_cutoff_hz': 20.0, 'torque_limit': 0.04, 'imu_timeout': 0.5, 'gain': 1.0},
        wall_timeout=30.0)
    assert sim.steps == 300  # 1/imu_rate sim seconds per tick
    assert 0 < sim.core.dropped < sim.steps
    assert ctrl.core.guard.accepted > 0 and not ctrl.core.guard.counts
    assert ctrl.core.watchdog.state is WatchdogState.ACTIVE
    assert np.linalg.norm(ctrl.core.torque) <= 0.04 * (1 + 1e-12)


def test_lockstep_refuses_the_realtime_only_sensor_options(context) -> None:
    with pytest.raises(ConfigError, match='need mode realtime'):
        SimulatorNode(context=context, parameter_overrides=_params({'latency': 0.1}))


def test_lockstep_handshake_resends_the_same_noisy_sample(context) -> None:
    """A controller that answered the first sample must see its re-sends as exact duplicates."""
    listener = rclpy.create_node('listener', context=context)
    samples: list[Imu] = []
    listener.create_subscription(Imu, 'imu', samples.append, RELIABLE)
    sim = SimulatorNode(context=context, parameter_overrides=_params(
        {'gyro_noise_std': NOISE, 'lockstep_timeout': 0.2}))
    executor = SingleThreadedExecutor(context=context)
    for node in (sim, listener):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: len(samples) >= 3, 20.0)
    finally:
        executor.shutdown()
        sim.destroy_node()
        listener.destroy_node()
    first = samples[0].angular_velocity
    assert all(s.angular_velocity == first and s.header.stamp == samples[0].header.stamp
               for s in samples)
    assert first.x != sim.plant.angular_velocity[0]  # the noise is really on
