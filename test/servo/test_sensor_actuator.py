# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Pure models between body and MSM: mounting, bias, low-pass, gyro model, actuator limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from msm_ros.errors import ConfigError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.limits import limit_norm, limit_slew
from msm_ros.servo.sensor import (
    DelayLine,
    GyroModel,
    LowPass,
    Mounting,
    RestBiasEstimator,
    lowpass_delay,
    lowpass_phase_lag,
)
from msm_ros.simulator.actuators import ActuatorModel, friction_energy_decay_time, friction_power

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
vectors = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array)


def test_mounting_rotates_sensor_rates_into_body_and_back() -> None:
    quat = [0.3, -0.5, 0.4, 0.7]
    mounting = Mounting.from_quaternion(quat)
    omega_sensor = np.array([0.1, -0.2, 0.3])
    body = mounting.to_body(omega_sensor)
    np.testing.assert_allclose(body, Rotation.from_quat(quat).apply(omega_sensor))
    np.testing.assert_allclose(mounting.to_sensor(body), omega_sensor, atol=1e-15)
    assert Mounting.from_quaternion([0, 0, 0, 2.0]).identity


@pytest.mark.parametrize('quat', [[0, 0, 0, 0], [0, 0, math.nan, 1], [0, 0, 1]])
def test_mounting_rejects_zero_nan_or_short_quaternions(quat: list[float]) -> None:
    with pytest.raises(ConfigError, match='quaternion'):
        Mounting.from_quaternion(quat)


def test_sensor_frame_inertia_has_the_body_principal_axes() -> None:
    rotation = Rotation.from_rotvec([0.4, -0.2, 0.9])
    mounting = Mounting.from_quaternion(rotation.as_quat())
    sensor_sigma = InertiaTensor.from_values(
        (rotation.as_matrix().T @ SIGMA.matrix @ rotation.as_matrix()).ravel())
    body = mounting.inertia_in_body(sensor_sigma, 'sensor')
    np.testing.assert_allclose(body.matrix, SIGMA.matrix, atol=1e-12)
    # the same torque law in either frame: τ_body = R τ(ω_sensor; σ_sensor)
    omega_sensor = np.array([0.05, 0.1, -0.02])
    np.testing.assert_allclose(
        MetriplecticLaw(body, 0.3).torque(mounting.to_body(omega_sensor)),
        mounting.to_body(MetriplecticLaw(sensor_sigma, 0.3).torque(omega_sensor)), atol=1e-15)


def test_rest_bias_estimate_is_the_mean_within_its_error() -> None:
    rng = np.random.default_rng(3)
    bias, noise, samples = np.array([0.01, -0.02, 0.005]), 0.003, 400
    estimator = RestBiasEstimator(samples)
    results = [estimator.add(bias + rng.normal(0.0, noise, 3)) for _ in range(samples)]
    assert all(r is None for r in results[:-1])
    assert np.all(np.abs(results[-1] - bias) < 4.0 * noise / math.sqrt(samples))


@pytest.mark.parametrize('rate', [50.0, 2000.0])
def test_lowpass_step_follows_the_cutoff_at_any_imu_rate(rate: float) -> None:
    cutoff, dt = 5.0, 1.0 / rate
    lowpass = LowPass(cutoff)
    lowpass(np.zeros(3), 0.0)
    steps = int(round(lowpass_delay(cutoff) / dt))  # one time constant 1/(2π f_c)
    for _ in range(steps):
        y = lowpass(np.ones(3), dt)
    np.testing.assert_allclose(y, 1.0 - math.exp(-1.0), atol=2.0 * 2 * math.pi * cutoff * dt)


def test_lowpass_lag_matches_a_sine_and_the_continuous_limit() -> None:
    cutoff, period, frequency = 5.0, 0.01, 2.0
    lowpass = LowPass(cutoff)
    t = np.arange(0.0, 5.0, period)
    y = np.array([lowpass(np.full(3, math.sin(2 * math.pi * frequency * s)), period)[0]
                  for s in t])
    tail = t > 2.0  # transient gone
    reference = np.exp(1j * 2 * math.pi * frequency * t[tail])
    measured = -np.angle(np.sum(y[tail] * reference.conj()) / -1j)
    assert measured == pytest.approx(lowpass_phase_lag(frequency, cutoff, period), abs=0.01)
    assert lowpass_phase_lag(frequency, cutoff, 1e-5) == pytest.approx(
        math.atan(frequency / cutoff), rel=1e-3)
    assert LowPass(0.0)(np.ones(3), period) is not None  # off: passes through


def test_gyro_adds_bias_noise_quantization_in_sensor_frame() -> None:
    mounting = Mounting.from_quaternion(Rotation.from_rotvec([0, 0, math.pi / 2]).as_quat())
    bias, noise, lsb = np.array([0.01, 0.0, -0.01]), 0.002, 1e-3
    gyro = GyroModel(mounting, noise_std=noise, bias=bias, quantization=lsb,
                     rng=np.random.default_rng(0))
    omega_body = np.array([0.1, 0.0, 0.0])
    samples = np.array([gyro.measure(omega_body) for _ in range(4000)])
    expected = mounting.to_sensor(omega_body) + bias
    np.testing.assert_allclose(samples.mean(axis=0), expected, atol=4 * noise / math.sqrt(4000))
    assert samples.std(axis=0) == pytest.approx(np.full(3, math.sqrt(noise**2 + lsb**2 / 12)),
                                                rel=0.1)
    np.testing.assert_allclose(samples / lsb, np.round(samples / lsb), atol=1e-9)
    assert GyroModel(Mounting.from_quaternion([0, 0, 0, 1])).exact


def test_gyro_drops_samples_at_its_dropout_probability() -> None:
    gyro = GyroModel(Mounting.from_quaternion([0, 0, 0, 1]), dropout_probability=0.25,
                     rng=np.random.default_rng(1))
    lost = sum(gyro.measure(np.ones(3)) is None for _ in range(4000)) / 4000
    assert lost == pytest.approx(0.25, abs=0.03)


def test_delay_line_delays_by_its_length_and_zero_passes() -> None:
    line = DelayLine[int](2)
    assert [line.push(i) for i in range(5)] == [None, None, 0, 1, 2]
    assert DelayLine[int](0).push(7) == 7


@settings(max_examples=200, deadline=None)
@given(omega=vectors, limit=st.floats(1e-3, 10.0))
def test_norm_limit_keeps_direction_so_servo_does_no_work(omega: np.ndarray, limit: float) -> None:
    torque = MetriplecticLaw(SIGMA, 1.0).torque(omega)
    limited, saturated = limit_norm(torque, limit)
    assert np.linalg.norm(limited) <= limit * (1 + 1e-12)
    # round-off of τ is relative to its terms ω²|L| ≤ 10|ω|³, not to |τ| (which can cancel)
    scale = max(10.0 * np.linalg.norm(omega) ** 4, 1e-300)
    assert abs(limited @ omega) <= 1e-12 * scale
    assert saturated == (np.linalg.norm(torque) > limit)
    np.testing.assert_allclose(np.cross(limited, torque), 0.0, atol=1e-9 * scale)


def test_component_clipping_would_break_the_zero_power() -> None:
    omega = np.array([0.3, -0.7, 0.5])
    torque = MetriplecticLaw(SIGMA, 1.0).torque(omega)
    limit = 0.5 * np.abs(torque).max()
    assert abs(np.clip(torque, -limit, limit) @ omega) > 1e-3 * np.linalg.norm(torque)
    assert abs(limit_norm(torque, limit)[0] @ omega) < 1e-15
    assert limit_norm(torque, math.inf) == (torque, False)
    assert limit_norm(torque, 0.0) == (torque, False)


def test_slew_limit_bounds_the_change_per_period() -> None:
    previous, command = np.zeros(3), np.array([3.0, 4.0, 0.0])
    limited = limit_slew(command, previous, max_rate=10.0, dt=0.1)
    np.testing.assert_allclose(limited, [0.6, 0.8, 0.0])
    assert limit_slew(command, previous, 0.0, 0.1) is command
    assert limit_slew(command, previous, math.inf, 0.1) is command
    np.testing.assert_allclose(limit_slew(command, None, 10.0, 0.1), [0.6, 0.8, 0.0])  # at rest
    np.testing.assert_array_equal(limit_slew(command, previous, 10.0, 0.0), previous)  # no time


def test_actuator_model_saturates_lags_and_adds_friction() -> None:
    actuator = ActuatorModel(torque_limit=1.0, time_constant=0.5, friction=0.1)
    omega = np.array([0.0, 0.0, 2.0])
    applied = actuator.apply(np.array([4.0, 0.0, 0.0]), omega, 0.5)
    np.testing.assert_allclose(applied, [1.0 - math.exp(-1.0), 0.0, -0.2])


def test_default_actuator_model_is_ideal() -> None:
    assert ActuatorModel().ideal


def _servo_run(friction: float, momentum: tuple[float, float, float] = (1.0, 0.1, 0.1),
               period: float = 0.1, steps: int = 150) -> tuple[float, float]:
    """MSM closed loop through the actuator model; returns (H − H₀, Σ friction power·h), J."""
    plant = RigidBodyPlant(SIGMA, np.array(momentum), period)
    actuator = ActuatorModel(friction=friction)
    predicted = 0.0
    for _ in range(steps):
        omega = plant.angular_velocity
        predicted += friction_power(omega, friction) * period
        plant.advance(actuator.apply(MetriplecticLaw(SIGMA, 1.0).torque(omega), omega, period),
                      period)
    return plant.energy - plant.initial_energy, predicted


def test_viscous_friction_takes_the_energy_its_power_predicts() -> None:
    """Friction breaks H conservation: dH/dt = −c|ω|², e-folding time I₃/(2c) on the axis."""
    friction = 0.02
    lost, predicted = _servo_run(friction)
    servo_only, _ = _servo_run(0.0)
    assert lost == pytest.approx(predicted + servo_only, rel=0.01)
    assert abs(servo_only) < 0.05 * abs(lost)  # the ideal MSM's sampled-data drift is tiny
    # on the major axis (where the servo rests) H decays as exp(−2ct/I₃)
    on_axis = (1.0, 0.0, 0.0)
    lost, _ = _servo_run(friction, on_axis)
    assert 1.0 + lost / SIGMA.hamiltonian(np.array(on_axis)) == pytest.approx(
        math.exp(-15.0 / friction_energy_decay_time(SIGMA, friction)), rel=1e-3)
