# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The gyrostat plant (msm_ros.physics.gyrostat): invariants, energy audit, plant rules."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msm_ros.errors import ConfigError
from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.physics.rigid_body import InertiaTensor

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
_C = 1.0 / np.sqrt(3.0)
PYRAMID = WheelSet.from_values(np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [_C, _C, _C]]).T,
                               [0.05, 0.04, 0.03, 0.05])
FREE = WheelLimits.from_values(4, torque=1e3, speed=1e6)


def _plant(limits: WheelLimits = FREE, dt: float = 0.1) -> GyrostatPlant:
    return GyrostatPlant(SIGMA, PYRAMID, limits, [1.0, 0.1, 0.1], [10.0, -5.0, 3.0, 20.0], dt)


def _total_energy(plant: GyrostatPlant) -> float:
    return plant.energy + plant.wheel_energy


def test_free_gyrostat_keeps_momentum_and_energy_to_round_off():
    # 10⁵ steps of 0.1 s (~30 s here); the invariants are quadratic, so Gauss–Legendre
    # keeps them at round-off, growing like a random walk
    plant = _plant()
    energy, norm = _total_energy(plant), np.linalg.norm(plant.total_momentum)
    zero = np.zeros(4)
    for _ in range(100_000):
        plant.advance(zero, 0.1)
    assert abs(_total_energy(plant) - energy) / energy < 1e-12
    assert abs(np.linalg.norm(plant.total_momentum) - norm) / norm < 1e-12
    assert abs(np.linalg.norm(plant.inertial_momentum) - norm) / norm < 1e-12
    # the inertial vector itself moves only by the order-4 attitude error
    drift = np.linalg.norm(plant.inertial_momentum - plant.initial_inertial_momentum)
    assert drift / norm < 1e-6


def test_energy_balance_equals_motor_work_to_round_off():
    plant = _plant()
    energy, norm = _total_energy(plant), np.linalg.norm(plant.total_momentum)
    rng = np.random.default_rng(7)
    for _ in range(2000):
        plant.advance(rng.normal(0.0, 0.02, 4), 0.1)
    assert abs(plant.motor_work) > 1e-2  # the motors did real work
    assert abs(_total_energy(plant) - energy - plant.motor_work) < 1e-13 * energy
    assert abs(np.linalg.norm(plant.total_momentum) - norm) < 1e-13 * norm
    assert abs(plant.energy - plant.initial_energy - plant.servo_work) < 1e-13 * energy


def test_friction_is_internal_momentum_kept_energy_dissipated():
    limits = WheelLimits.from_values(4, torque=1e3, speed=1e6, coulomb=1e-3, viscous=1e-3)
    plant = _plant(limits)
    energy, norm = _total_energy(plant), np.linalg.norm(plant.total_momentum)
    for _ in range(500):
        plant.advance(np.zeros(4), 0.1)
    assert plant.friction_work < -1e-2
    assert abs(_total_energy(plant) - energy - plant.friction_work) < 1e-13 * energy
    assert abs(np.linalg.norm(plant.total_momentum) - norm) < 1e-13 * norm


def _mass_matrix_rhs(torque: np.ndarray):
    """Newton–Euler in (ω, Ω), written apart from the plant: the whole gyrostat's momentum
    h = (σ + G J Gᵀ)ω + G J Ω obeys dh/dt = h × ω, each wheel J(ĝ·ω̇ + Ω̇) = u."""
    g, j = PYRAMID.axes, np.diag(PYRAMID.inertia)
    n = g.shape[1]
    mass = np.block([[SIGMA.matrix + g @ j @ g.T, g @ j], [j @ g.T, j]])

    def rhs(_t, x):
        omega, speeds = x[:3], x[3:]
        h = (SIGMA.matrix + g @ j @ g.T) @ omega + g @ j @ speeds
        return np.linalg.solve(mass, np.concatenate([np.cross(h, omega), torque]))[:3 + n]
    return rhs


def test_gyrostat_matches_the_mass_matrix_form_under_scipy():
    torque = np.array([0.01, -0.02, 0.005, 0.015])
    plant = _plant(dt=0.01)
    start = np.concatenate([plant.angular_velocity, plant.speeds])
    for _ in range(200):
        plant.advance(torque, 0.1)
    ref = solve_ivp(_mass_matrix_rhs(torque), (0.0, 20.0), start, method='DOP853',
                    rtol=1e-12, atol=1e-14).y[:, -1]
    np.testing.assert_allclose(plant.angular_velocity, ref[:3], atol=1e-9)
    np.testing.assert_allclose(plant.speeds, ref[3:], atol=1e-8)


def test_torque_past_the_speed_limit_is_refused():
    limits = WheelLimits.from_values(2, torque=0.1, speed=100.0)
    applied, limited = limits.apply(np.array([0.05, 0.05]), np.array([100.0, -100.0]))
    assert applied.tolist() == [0.0, 0.05]  # speeding up is refused, slowing down is not
    assert limited.tolist() == [True, False]


def test_power_limit_caps_the_torque_at_speed():
    limits = WheelLimits.from_values(2, torque=0.1, speed=1e3, power=2.0)
    applied, _ = limits.apply(np.array([0.1, -0.1]), np.array([50.0, 10.0]))
    assert applied.tolist() == pytest.approx([0.04, -0.1])


def test_torque_limit_clips_each_wheel():
    limits = WheelLimits.from_values(2, torque=[0.1, 0.2], speed=1e3)
    applied, limited = limits.apply(np.array([0.5, -0.5]), np.zeros(2))
    assert applied.tolist() == [0.1, -0.2]
    assert limited.all()


def test_wheel_parameters_of_the_wrong_count_are_refused():
    with pytest.raises(ConfigError, match='wheel_inertia'):
        WheelSet.from_values(np.eye(3), [0.1, 0.1])
    with pytest.raises(ConfigError, match='initial_wheel_speeds'):
        GyrostatPlant(SIGMA, PYRAMID, FREE, [1.0, 0.0, 0.0], [1.0, 2.0], 0.1)
