# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's body without ROS (msm_ros.simulator.core)."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.errors import ConfigError
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.lockstep import Lockstep
from msm_ros.simulator.parameters import simulator_specs


def body(*, lockstep: bool = True, **overrides) -> SimulatorCore:
    return SimulatorCore(parse_parameters(simulator_specs(), overrides), lockstep=lockstep)


def test_exact_gyro_reports_sigma_inverse_l_at_the_sim_time():
    sim = body(duration=0.3)
    first = sim.measure()
    assert first.stamp_ns == 0 and first.omega == pytest.approx([0.1, 0.02, 0.1], rel=1e-15)
    sim.step((0.0, 0.0, 0.0))
    assert sim.measure().stamp_ns == 100_000_000 and not sim.done
    sim.step((0.0, 0.0, 0.0))
    sim.step((0.0, 0.0, 0.0))
    assert sim.done and sim.steps == 3


def test_latency_delays_by_whole_periods_lockstep_refuses_it():
    with pytest.raises(ConfigError, match='latency need mode realtime'):
        body(latency=0.2)
    sim = body(lockstep=False, mode='realtime', latency=0.2)
    stamps = []
    for _ in range(4):
        sample = sim.measure()
        stamps.append(None if sample is None else sample.stamp_ns)
        sim.step((0.0, 0.0, 0.0))
    assert stamps == [None, None, 0, 100_000_000]


def test_a_rotated_biased_gyro_reports_in_the_sensor_frame():
    quarter = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]  # 90° about z
    sim = body(sensor_to_body=quarter, gyro_bias=[0.01, 0.0, 0.0])
    omega = np.array([0.1, 0.02, 0.1])  # body frame: σ⁻¹L of the default L(0)
    expected = np.array([omega[1] + 0.01, -omega[0], omega[2]])
    np.testing.assert_allclose(sim.measure().omega, expected, rtol=1e-12)


def test_off_frame_or_non_finite_wrench_is_refused_counted():
    sim = body(body_frame_id='base_link')
    assert sim.take_wrench('base_link', [0.5, -1.0, 2.0]) == ((0.5, -1.0, 2.0), '')
    torque, reason = sim.take_wrench('imu', (1.0, 0.0, 0.0))
    assert torque is None and "frame_id 'imu' is not the body frame 'base_link'" in reason
    assert sim.take_wrench('base_link', (0.0, np.nan, 0.0)) == (None, 'non-finite torque')
    assert sim.take_wrench('base_link', (1e308, 1e308, 1e308))[0] == (1e308, 1e308, 1e308)
    assert sim.malformed_command('7 bytes') == (None, 'malformed: 7 bytes')
    assert (sim.rejected_frames, sim.malformed) == (1, 1)


def test_report_is_the_summary_with_step_and_command_counters():
    sim = body(duration=0.2)
    sim.take_wrench('other', (0.0, 0.0, 0.0))
    sim.malformed_command('x')
    sim.malformed_command('y')
    sim.step((0.0, 0.0, 0.0))
    report = sim.report(sim.summary(), Lockstep(1.0, now=0.0))
    assert report.items() >= {'steps': 1, 'missed_replies': 0, 'stale_replies': 0,
                              'rejected_frames': 1, 'malformed_wrenches': 2}.items()
    assert report['rejected_commands'] == {'wrong_length': 0, 'unknown_joint': 0,
                                           'non_finite': 0, 'wrong_frame': 0}
    assert report.keys() >= sim.summary().as_dict().keys()


def test_a_command_sample_is_taken_by_the_rule_of_the_actuation():
    wrench = body()
    assert wrench.take_command('body', [0.1, 0.0, 0.0]) == ((0.1, 0.0, 0.0), '')
    motors = body(actuation='motors')
    names_efforts = [('a', 'b', 'c'), (0.1, 0.2, 0.3)]  # what JointStateDecoder reads
    torque, reason = motors.take_command('ignored', names_efforts)
    assert torque is None and 'not the joints' in reason
    assert motors.take_command('', [(), (0.0, 0.0, 0.0)]) == ((0.0, 0.0, 0.0), '')
    dipole = body(actuation='magnetorquer')
    dipole.measure_field()
    torque, reason = dipole.take_command('imu', [1.0, 0.0, 0.0])
    assert torque is None and "dipole frame_id 'imu'" in reason
    assert dipole.take_command('body', [0.0, 0.0, 0.0])[0] == (0.0, 0.0, 0.0)
    assert dipole.dipole == (0.0, 0.0, 0.0) and dipole.rejected_frames == 0
