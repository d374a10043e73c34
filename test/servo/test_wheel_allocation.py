# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Wheel allocation (msm_ros.servo.wheels): cancellation, one common factor, null space,
feasibility, and the paper's cases driven by wheels against the wrench path."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.apps.paper import CASES, PAPER_INERTIA
from msm_ros.law.convergence import alignment_angles, settling_time
from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.wheels import WheelAllocator, simulate_wheel_loop, wheel_feasibility

SIGMA = InertiaTensor.from_values(PAPER_INERTIA)
_S, _C = np.sin(np.radians(30.0)), np.cos(np.radians(30.0))
ORTHOGONAL = np.eye(3)
PYRAMID = np.array([[_C, 0.0, _S], [0.0, _C, _S], [-_C, 0.0, _S], [0.0, -_C, _S]]).T


def _allocator(axes: np.ndarray, *, inertia: float = 0.05, torque: float = 1.0,
               speed: float = 600.0, bias: float = 0.0, power: float = 0.0,
               hold: bool = True, null_gain: float = 0.1) -> WheelAllocator:
    wheels = WheelSet.from_values(axes, inertia)
    n = wheels.count
    return WheelAllocator(wheels, np.full(n, torque), np.full(n, speed), np.full(n, power),
                          0.1, np.full(n, bias), null_gain, inertia=SIGMA if hold else None)


def _plant(allocator: WheelAllocator, initial, speeds=None) -> GyrostatPlant:
    n = allocator.wheels.count
    limits = WheelLimits.from_values(n, torque=allocator.torque_limits,
                                     speed=allocator.speed_limits, power=allocator.power_limits)
    return GyrostatPlant(SIGMA, allocator.wheels, limits, initial,
                         np.zeros(n) if speeds is None else speeds, 0.1)


def _body_torque(allocator: WheelAllocator, commands, omega, speeds) -> np.ndarray:
    """What the body feels beyond L × ω: −G u − ω × G h_s (the gyrostat's body equation)."""
    wheels = allocator.wheels
    stored = wheels.axes @ wheels.momenta(omega, speeds)
    return -wheels.axes @ commands - np.cross(omega, stored)


@pytest.mark.parametrize('axes', [ORTHOGONAL, PYRAMID], ids=['orthogonal', 'pyramid'])
def test_wheels_give_the_request_with_the_coupling_cancelled(axes):
    allocator = _allocator(axes, hold=False)
    omega, speeds = np.array([0.1, -0.05, 0.2]), np.linspace(-50.0, 80.0, axes.shape[1])
    torque = np.array([0.01, 0.02, -0.015])
    result = allocator.allocate(torque, omega, speeds)
    assert result.scale == 1.0 and result.reason is None
    np.testing.assert_allclose(_body_torque(allocator, result.commands, omega, speeds),
                               torque, atol=1e-15)


def test_limits_scale_the_request_by_one_factor_kept_parallel():
    allocator = _allocator(PYRAMID, torque=0.05, hold=False, null_gain=0.0)
    omega, speeds = np.array([0.1, -0.05, 0.2]), np.array([2.0, -2.0, 1.0, 0.0])
    torque = np.cross(omega, [3.0, 1.0, -2.0])  # ⊥ ω, far beyond 0.05 N·m per wheel
    result = allocator.allocate(torque, omega, speeds)
    assert 0.0 < result.scale < 1.0 and result.limiting is not None
    assert np.max(np.abs(result.commands)) <= 0.05 + 1e-15
    body = _body_torque(allocator, result.commands, omega, speeds)
    np.testing.assert_allclose(body, result.scale * torque, atol=1e-15)
    assert abs(body @ omega) < 1e-15 * np.linalg.norm(body)  # still workless


def test_a_wheel_near_its_speed_limit_scales_not_turns_request():
    allocator = _allocator(ORTHOGONAL, hold=False)
    omega = np.zeros(3)
    # wheel x at Ω_max: the request needs it faster (u_x > 0 ⇒ τ_x < 0), so s = 0
    result = allocator.allocate([-0.1, 0.05, 0.0], omega, [600.0, 0.0, 0.0])
    assert result.scale == 0.0 and result.limiting == 0
    assert np.all(result.commands == 0.0)
    # slowing it down is allowed in full
    assert allocator.allocate([0.1, 0.05, 0.0], omega, [600.0, 0.0, 0.0]).scale == 1.0


def test_power_limit_enters_the_common_factor():
    allocator = _allocator(ORTHOGONAL, power=1.0, hold=False)
    result = allocator.allocate([-0.1, -0.1, 0.0], np.zeros(3), [100.0, 1.0, 0.0])
    assert result.scale == pytest.approx(0.1)  # |u Ω| ≤ 1 W at 100 rad/s: u ≤ 0.01 N·m
    assert np.all(np.abs(result.commands * [100.0, 1.0, 0.0]) <= 1.0 + 1e-12)


def test_null_space_drives_speeds_to_bias_without_body_torque():
    allocator = _allocator(PYRAMID, bias=50.0, hold=False)
    speeds = np.array([0.0, 50.0, 150.0, 0.0])
    result = allocator.allocate(np.zeros(3), np.zeros(3), speeds)
    assert result.null_scale == 1.0
    np.testing.assert_allclose(PYRAMID @ result.commands, 0.0, atol=1e-15)
    null = np.array([1.0, -1.0, 1.0, -1.0]) / 2.0  # the pyramid's null space
    plant = _plant(allocator, [0.0, 0.0, 0.0], speeds)
    before = abs(null @ (plant.speeds - 50.0))
    for _ in range(300):
        plant.advance(allocator.allocate(np.zeros(3), plant.angular_velocity,
                                         plant.speeds).commands, 0.1)
    assert abs(null @ (plant.speeds - 50.0)) < 0.1 * before
    assert np.linalg.norm(plant.momentum) < 1e-12  # the body never felt a torque


@pytest.mark.parametrize('bad', [([np.nan, 0.0, 0.0], [0.0] * 3, [0.0] * 4),
                                 ([0.0] * 3, [0.0, np.inf, 0.0], [0.0] * 4),
                                 ([0.0] * 3, [0.0] * 3, [0.0] * 3),
                                 ([0.0] * 3, [0.0] * 3, [0.0, np.nan, 0.0, 0.0])],
                         ids=['torque', 'omega', 'count', 'speed'])
def test_bad_inputs_command_zero_with_a_reason(bad):
    result = _allocator(PYRAMID).allocate(*bad)
    assert result.reason and np.all(result.commands == 0.0)


def test_feasibility_predicts_case_3_saturation_small_wheels():
    law = CASES[2].law(SIGMA)  # figures 5–6: L(0) = (.1, .1, 1) onto the major axis
    small = WheelSet.from_values(ORTHOGONAL, 0.01)
    verdict = wheel_feasibility(law, CASES[2].initial, small, np.full(3, 100.0))
    assert not verdict.feasible and verdict.saturation_time is not None
    assert verdict.target_momentum - verdict.total_momentum > 2.0  # |L| grows 1 → 3.17
    large = wheel_feasibility(law, CASES[2].initial, small, np.full(3, 600.0))
    assert large.feasible and np.max(large.peak_speeds) < 600.0


def test_small_wheels_saturate_gracefully_and_bias_postpones():
    case = CASES[2]
    law = case.law(SIGMA)
    first: dict[str, float] = {}
    loaded = 40.0 * np.array([1.0, -1.0, 1.0, -1.0])  # momentum left in the null space
    for name, gain in (('no bias', 0.0), ('bias', 0.1)):
        allocator = _allocator(PYRAMID, inertia=0.01, speed=100.0, null_gain=gain)
        plant = _plant(allocator, case.initial, loaded)
        saturated_at = None
        for k in range(2000):
            omega = plant.angular_velocity
            result = allocator.allocate(law.torque(omega), omega, plant.speeds)
            if result.saturated and saturated_at is None:
                saturated_at = 0.1 * k
                assert result.limiting is not None  # diagnostics name the wheel
            plant.advance(result.commands, 0.1)
        assert saturated_at is not None
        first[name] = saturated_at
        assert plant.limited == 0  # the plant never had to refuse a torque
        assert abs(plant.energy / plant.initial_energy - 1.0) < 1e-3  # no work on the body
    assert first['bias'] > first['no bias'] + 5.0


def _alignment_time(times, momenta, law) -> float | None:
    return settling_time(times, np.degrees(alignment_angles(momenta, SIGMA,
                                                            law.target.index)), 1.0)


def _wrench_path(case, duration: float):
    law = case.law(SIGMA)
    plant = RigidBodyPlant(SIGMA, np.array(case.initial), 0.1)
    momenta = [plant.momentum.copy()]
    for _ in range(int(round(duration / 0.1))):
        plant.advance(law.torque(plant.angular_velocity), 0.1)
        momenta.append(plant.momentum.copy())
    return 0.1 * np.arange(len(momenta)), np.array(momenta), plant


@pytest.mark.parametrize('axes', [ORTHOGONAL, PYRAMID], ids=['orthogonal', 'pyramid'])
@pytest.mark.parametrize('case', CASES, ids=[case.name for case in CASES])
def test_unsaturated_wheels_align_as_the_wrench_path(case, axes):
    law = case.law(SIGMA)
    times, path, _ = _wrench_path(case, 1000.0)
    reference = _alignment_time(times, path, law)
    duration = 1.06 * reference + 2.0
    end = SIGMA.hamiltonian(path[int(round(duration / 0.1))])
    wrench_drift = abs(end / SIGMA.hamiltonian(path[0]) - 1.0)
    allocator = _allocator(axes)
    plant = _plant(allocator, case.initial)
    times, momenta, saturated = simulate_wheel_loop(law, plant, allocator, duration)
    aligned = _alignment_time(times, momenta, law)
    assert saturated == 0 and aligned is not None
    assert abs(aligned - reference) <= 0.05 * reference
    assert abs(plant.energy / plant.initial_energy - 1.0) <= wrench_drift
