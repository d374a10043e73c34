# SPDX-License-Identifier: Apache-2.0
"""The simulator's actuator and field models (msm_ros.simulator.actuators) and the
controller's magnetorquer stage (msm_ros.controller.field), pure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.controller.field import FieldFault, FieldStep
from msm_ros.environment.geomagnetic import DipoleOrbitField
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.allocation import ActuatorSet
from msm_ros.servo.sensor import Mounting
from msm_ros.simulator.actuators import CommandFault, FieldModel, MotorModel, dipole_command_torque

IDENTITY = Mounting.from_quaternion([0.0, 0.0, 0.0, 1.0])
TILTED = Mounting.from_quaternion([0.0, 0.0, math.sin(0.3), math.cos(0.3)])  # 34° about z
MOTORS = MotorModel(('a', 'b', 'c'), ActuatorSet.from_values(np.diag([1.0, 2.0, 0.5]), 0.1))
SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
LAW = MetriplecticLaw(SIGMA, 0.1)
FIELD = (2e-5, -1e-5, 3e-5)  # T


def test_joint_commands_by_position_or_name_give_same_torque():
    by_position, fault, _ = MOTORS.torque([], [0.05, -0.02, 0.08])
    by_name, _, _ = MOTORS.torque(['c', 'a', 'b'], [0.08, 0.05, -0.02])
    assert fault is None and by_position == pytest.approx((0.05, -0.04, 0.04), abs=1e-15)
    assert by_name == by_position


def test_a_motor_over_its_limit_clips_on_its_own_and_is_counted():
    motors = MotorModel(MOTORS.joints, MOTORS.actuators)
    torque, fault, _ = motors.torque([], [0.3, 0.0, -0.1])
    assert fault is None and torque == pytest.approx((0.1, 0.0, -0.05))
    assert motors.clipped == 1


@pytest.mark.parametrize('names, efforts, fault', [
    ([], [0.1, 0.1], CommandFault.WRONG_LENGTH),
    (['a', 'b'], [0.1, 0.1, 0.1], CommandFault.WRONG_LENGTH),
    (['a', 'b', 'x'], [0.1, 0.1, 0.1], CommandFault.UNKNOWN_JOINT),
    (['a', 'a', 'b'], [0.1, 0.1, 0.1], CommandFault.UNKNOWN_JOINT),
    ([], [0.1, math.nan, 0.1], CommandFault.NON_FINITE),
])
def test_bad_joint_command_applies_nothing_naming_the_reason(names, efforts, fault):
    torque, found, reason = MOTORS.torque(names, efforts)
    assert torque is None and found is fault and reason


def test_dipole_torque_is_m_cross_b():
    m = (1.0, -2.0, 0.5)
    torque, fault, _ = dipole_command_torque('body', 'body', m, FIELD)
    assert fault is None
    np.testing.assert_allclose(torque, np.cross(m, FIELD), rtol=0.0, atol=1e-20)


def test_off_frame_or_non_finite_dipole_is_refused_with_cause():
    m = (1.0, -2.0, 0.5)
    assert dipole_command_torque('sensor', 'body', m, FIELD)[1] is CommandFault.WRONG_FRAME
    fault = dipole_command_torque('body', 'body', (math.nan, 0.0, 0.0), FIELD)[1]
    assert fault is CommandFault.NON_FINITE


def test_field_model_rotates_orbit_b_into_body_then_sensor():
    orbit = DipoleOrbitField()
    model = FieldModel(orbit, TILTED, bias=(1e-7, 0.0, 0.0))
    quaternion = (0.0, math.sin(0.2), 0.0, math.cos(0.2))  # body → ECI
    body = model.true_field(100.0, quaternion)
    np.testing.assert_allclose(
        body, Rotation.from_quat(quaternion).apply(orbit.inertial(100.0), inverse=True),
        rtol=0.0, atol=1e-18)
    sensor = model.measure(body)
    np.testing.assert_allclose(TILTED.to_body(np.array(sensor) - (1e-7, 0.0, 0.0)), body,
                               rtol=0.0, atol=1e-18)
    assert 2.4e-5 < np.linalg.norm(body) < 4.6e-5  # the LEO range of the docs


def test_magnetometer_noise_has_the_set_spread():
    model = FieldModel(DipoleOrbitField(), IDENTITY, noise_std=1e-7,
                       rng=np.random.default_rng(3))
    samples = np.array([model.measure(FIELD) for _ in range(4000)]) - FIELD
    assert np.std(samples) == pytest.approx(1e-7, rel=0.05)
    assert np.all(np.abs(np.mean(samples, axis=0)) < 1e-8)


def stage(**overrides) -> FieldStep:
    options = {'dipole_limit': 0.0, 'frame_id': 'body', 'mounting': IDENTITY, 'timeout': 0.5}
    return FieldStep(LAW, **{**options, **overrides})


def test_the_dipole_delivers_the_workless_part_of_the_msm_torque():
    magnetorquer = stage()
    omega = (0.1, 0.02, 0.1)
    assert magnetorquer.on_field(1, 'body', FIELD, now=0.0) is None
    dipole, torque, fault = magnetorquer.command(omega, now=0.1)
    assert fault is None
    np.testing.assert_allclose(torque, np.cross(dipole, FIELD), rtol=1e-12, atol=0.0)
    tau = np.array(torque)
    scale = np.linalg.norm(tau) * np.linalg.norm(omega)
    assert abs(tau @ omega) <= 1e-12 * scale and abs(tau @ FIELD) <= 1e-12 * np.linalg.norm(
        tau) * np.linalg.norm(FIELD)
    momentum = SIGMA.angular_momentum(np.array(omega))
    assert momentum @ tau > 0.0  # the Casimir moves with the sign of the gain


def test_sensor_frame_field_is_rotated_into_the_body_frame():
    plain, mounted = stage(), stage(mounting=TILTED, frame_id='mag')
    plain.on_field(1, 'body', FIELD, now=0.0)
    mounted.on_field(1, 'mag', TILTED.to_sensor(np.array(FIELD)).tolist(), now=0.0)
    np.testing.assert_allclose(mounted.field, FIELD, rtol=0.0, atol=1e-18)
    np.testing.assert_allclose(mounted.command((0.1, 0.02, 0.1), now=0.0)[0],
                               plain.command((0.1, 0.02, 0.1), now=0.0)[0], rtol=1e-9)


def test_the_dipole_limit_scales_the_command_by_one_factor():
    free, limited = stage(), stage(dipole_limit=1.0)
    for magnetorquer in (free, limited):
        magnetorquer.on_field(1, 'body', FIELD, now=0.0)
    omega = (0.3, -0.2, 0.5)
    m_free = np.array(free.command(omega, now=0.0)[0])
    m_limited = np.array(limited.command(omega, now=0.0)[0])
    assert np.max(np.abs(m_free)) > 1.0 and np.max(np.abs(m_limited)) == pytest.approx(1.0)
    np.testing.assert_allclose(np.cross(m_free, m_limited), 0.0, atol=1e-12)


@pytest.mark.parametrize('frame, field, fault', [
    ('camera', FIELD, FieldFault.WRONG_FRAME),
    ('body', (math.nan, 0.0, 1e-5), FieldFault.NON_FINITE),
])
def test_bad_field_sample_is_refused_counted_last_good_kept(frame, field, fault):
    magnetorquer = stage()
    magnetorquer.on_field(1, 'body', FIELD, now=0.0)
    assert magnetorquer.on_field(2, frame, field, now=0.1) is fault
    assert magnetorquer.counts[fault] == 1 and magnetorquer.field == FIELD
    assert magnetorquer.field_stamp_ns == 1


def test_stale_or_missing_field_gives_counted_zero_dipole():
    magnetorquer = stage(timeout=0.5)
    assert magnetorquer.command((0.1, 0.02, 0.1), now=0.0) == ((0.0,) * 3, (0.0,) * 3,
                                                               FieldFault.STALE)
    magnetorquer.on_field(1, 'body', FIELD, now=1.0)
    assert magnetorquer.command((0.1, 0.02, 0.1), now=1.4)[2] is None
    assert magnetorquer.command((0.1, 0.02, 0.1), now=1.6)[:2] == ((0.0,) * 3, (0.0,) * 3)
    assert magnetorquer.counts[FieldFault.STALE] == 2
    assert dict(magnetorquer.diagnostics())['rejected field_stale'] == '2'


def test_a_field_parallel_to_omega_gives_zero_dipole_counted():
    magnetorquer = stage()
    magnetorquer.on_field(1, 'body', (0.0, 0.0, 3e-5), now=0.0)
    dipole, torque, fault = magnetorquer.command((0.0, 1e-5, 0.2), now=0.0)
    assert fault is FieldFault.PARALLEL and dipole == torque == (0.0, 0.0, 0.0)
