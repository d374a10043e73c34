# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Sample validation, watchdog and diagnostics content (pure)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msm_ros.controller.diagnostics import ControllerState, InputWindow, assess
from msm_ros.controller.input_guard import Rejection, SampleGuard
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.core import Level, Watchdog, WatchdogState


def test_guard_rejects_each_bad_sample_with_its_counted_cause() -> None:
    guard = SampleGuard('imu', max_angular_rate=10.0)
    assert guard.check(0, 'imu', 0.0, 0.1, 0.0) is None  # simulated time starts at 0
    assert guard.check(100, 'imu', 0.0, 0.1, 0.0) is None
    cases = [((200, 'body', 0.0, 0.0, 0.0), Rejection.WRONG_FRAME),
             ((200, 'imu', math.nan, 0.0, 0.0), Rejection.NON_FINITE),
             ((200, 'imu', 0.0, math.inf, 0.0), Rejection.NON_FINITE),
             ((200, 'imu', 0.0, 0.0, -11.0), Rejection.ABSURD_RATE),
             ((100, 'imu', 0.0, 0.0, 0.0), Rejection.DUPLICATE_STAMP),
             ((50, 'imu', 0.0, 0.0, 0.0), Rejection.OUT_OF_ORDER),
             ((0, 'imu', 0.0, 0.0, 0.0), Rejection.ZERO_STAMP)]
    for sample, cause in cases:
        assert guard.check(*sample) is cause
    assert guard.last_stamp == 100 and guard.accepted == 2
    assert guard.counts[Rejection.NON_FINITE] == 2 and sum(guard.counts.values()) == 7
    guard.restart()
    assert guard.check(50, 'imu', 0.0, 0.0, 0.0) is None  # a new stream may restart time


def test_guard_without_a_finite_limit_still_rejects_infinite_rates() -> None:
    guard = SampleGuard('imu', max_angular_rate=math.inf)
    assert guard.check(1, 'imu', 1e300, -1e300, 0.0) is None
    assert guard.check(2, 'imu', 0.0, -math.inf, 0.0) is Rejection.NON_FINITE


def test_guard_takes_a_new_rate_limit_and_refuses_stamp_zero_after_a_negative_one() -> None:
    guard = SampleGuard('imu', max_angular_rate=10.0)
    assert guard.check(-5, 'imu', 5.0, 0.0, 0.0) is None  # a stream's first: any stamp
    guard.max_angular_rate = 1.0  # as the controller sets it when the parameter changes
    assert guard.check(-4, 'imu', 5.0, 0.0, 0.0) is Rejection.ABSURD_RATE
    assert guard.check(0, 'imu', 0.5, 0.0, 0.0) is Rejection.ZERO_STAMP
    assert guard.check(3, 'imu', 0.5, -1.0, 1.0) is None and guard.max_angular_rate == 1.0


def test_guard_with_empty_frame_accepts_any_frame() -> None:
    assert SampleGuard('', 1.0).check(1, 'whatever', 0.0, 0.0, 0.0) is None


def test_watchdog_zeroes_once_per_silence_and_resumes() -> None:
    dog = Watchdog(0.5)
    assert not dog.poll(100.0) and dog.state is WatchdogState.WAITING
    dog.feed(0.0)
    assert not dog.poll(0.4)
    assert dog.poll(0.6) and dog.state is WatchdogState.TIMED_OUT
    assert not dog.poll(0.7) and not dog.poll(5.0)
    dog.feed(6.0)
    assert dog.state is WatchdogState.ACTIVE and dog.poll(6.6) and dog.trips == 2


def _state(**changes) -> ControllerState:
    window = InputWindow()
    for saturated in (True, False, False, False):
        window.add(0.002, saturated)
    defaults = {'window': window, 'window_seconds': 2.0, 'watchdog': WatchdogState.ACTIVE,
                'silence': 0.01, 'imu_timeout': 0.5, 'rejected': {}, 'rejected_in_window': 0,
                'qos_incompatible': 0, 'inertia': InertiaTensor.from_values([10.0, 5.0, 1.0]),
                'gain': 0.1, 'omega': np.array([0.1, 0.0, 0.0]),
                'torque': np.array([0.0, 0.01, 0.0])}
    return ControllerState(**{**defaults, **changes})


def test_diagnostics_report_rate_saturation_and_last_physics() -> None:
    level, message, values = assess(_state())
    values = dict(values)
    assert (level, message) == (Level.OK, 'ok')
    assert float(values['input rate [Hz]']) == 2.0
    assert float(values['saturation ratio']) == 0.25
    assert float(values['H [J]']) == pytest.approx(0.5 * 10.0 * 0.1**2)
    assert float(values['|L|^2 [N^2 m^2 s^2]']) == pytest.approx(1.0)
    assert float(values['alignment to L(1) [deg]']) == pytest.approx(0.0, abs=1e-9)
    assert float(values['servo power tau.omega [W]']) == 0.0


@pytest.mark.parametrize('changes, level, reason', [
    ({'watchdog': WatchdogState.TIMED_OUT, 'silence': 0.9}, Level.ERROR, 'no imu'),
    ({'watchdog': WatchdogState.WAITING, 'silence': None, 'omega': None}, Level.WARN, 'waiting'),
    ({'rejected': {Rejection.NON_FINITE: 3}, 'rejected_in_window': 3}, Level.WARN,
     'non_finite 3'),
    ({'qos_incompatible': 1}, Level.ERROR, 'incompatible QoS'),
    ({'saturation_warn_ratio': 0.1}, Level.WARN, 'saturated'),
])
def test_diagnostics_level_and_reason_name_the_problem(changes, level, reason) -> None:
    got, message, values = assess(_state(**changes))
    assert got is level and reason in message
    assert dict(values)['rejected non_finite'] == str(changes.get('rejected', {}).get(
        Rejection.NON_FINITE, 0))
