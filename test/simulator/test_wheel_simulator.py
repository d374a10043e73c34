# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator core with ``actuation: wheels`` (pure): commands in, joint states out."""

from __future__ import annotations

import math

import pytest

from msm_ros.errors import ConfigError
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.lockstep import Lockstep
from msm_ros.simulator.parameters import simulator_specs

JOINTS = ('motor_x', 'motor_y', 'motor_z')


def _core(**overrides) -> SimulatorCore:
    values = parse_parameters(simulator_specs(), {'actuation': 'wheels', **overrides})
    return SimulatorCore(values, lockstep=True)


def test_joint_states_report_angle_speed_and_applied_torque():
    core = _core(initial_wheel_speeds=[10.0, 0.0, -5.0], actuator_limits=[0.02])
    torque, reason = core.take_command('', (JOINTS, (0.05, 0.0, 0.01)))
    assert reason == '' and torque == (0.05, 0.0, 0.01)
    core.step(torque)
    names, angles, speeds, efforts = core.measure_wheels()
    assert names == JOINTS
    assert efforts == [0.02, 0.0, 0.01]  # clipped at actuator_limits by the plant
    assert speeds[0] > 10.0 and speeds[2] > -5.0
    assert angles[0] == pytest.approx(1.01, rel=1e-3)  # 10 rad/s + 2 rad/s² for 0.1 s


@pytest.mark.parametrize('names, efforts, fault', [
    ((), (0.1, 0.0), 'wrong_length'),
    (('a', 'b', 'c'), (0.1, 0.0, 0.0), 'unknown_joint'),
    ((), (math.nan, 0.0, 0.0), 'non_finite')])
def test_bad_joint_commands_are_refused_and_counted(names, efforts, fault):
    core = _core()
    torque, reason = core.take_command('', (names, efforts))
    assert torque is None and reason
    assert core.report(core.summary(), Lockstep(1.0, now=0.0))['rejected_commands'][fault] == 1


def test_summary_gives_wheel_speeds_energy_and_momentum_drift():
    core = _core(initial_wheel_speeds=[5.0])
    for _ in range(20):
        core.step((0.01, -0.01, 0.0))
    wheels = core.report(core.summary(0.1), Lockstep(1.0, now=0.0))['wheels']
    assert len(wheels['wheel_speeds']) == 3 and wheels['peak_wheel_speeds'][0] > 5.0
    assert wheels['motor_energy'] > 0.0
    assert wheels['relative_inertial_momentum_drift'] < 1e-9


def test_lockstep_zero_command_has_one_value_per_wheel():
    assert _core(joints=['a', 'b', 'c', 'd'], actuator_axes=[1.0, 0, 0, 1, 0, 1, 0, 1, 0, 0,
                                                             1, 1],
                 actuator_limits=[0.1]).zero_command == (0.0,) * 4


def test_wheels_need_the_reduced_model():
    with pytest.raises(ConfigError, match='reduced'):
        _core(model='canonical')
