# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of ``simulator``: the body, its sensors, actuators and field."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from msm_ros.errors import ConfigError
from msm_ros.servo.spec import (
    INT_MAX,
    STRING_ARRAY,
    Spec,
    actuator_set_specs,
    command_source_spec,
    finite,
    inertia_spec,
    integer,
    numbers,
    one_of,
    sensor_to_body_spec,
    vector3,
    visualization_specs,
)
from msm_ros.servo.wheels import non_negatives, wheel_specs

__all__ = ['simulator_specs', 'sensor_specs', 'field_specs', 'wheel_plant_specs',
           'space_specs', 'check_simulator']


def simulator_specs() -> list[Spec]:
    """The parameters of ``simulator``, including :func:`sensor_specs`."""
    return [
        inertia_spec('body frame', read_only=True),
        Spec('initial_angular_momentum', [1.0, 0.1, 0.1],
             'L(0) in the body frame, N·m·s', vector3, read_only=True),
        Spec('mode', 'lockstep', 'lockstep (wait for the wrench of each sample) or realtime '
             '(wall-clock paced, torque held from the latest wrench)',
             one_of('lockstep', 'realtime'), read_only=True),
        Spec('model', 'reduced', 'reduced (L, eq. MPdotL) or canonical (Euler angles and '
             'conjugate momenta (χ, p), eq022; msm_ros.law.canonical)',
             one_of('reduced', 'canonical'), read_only=True),
        Spec('dt', 0.1, 'Integration step bound, s (Gauss–Legendre order 4)', finite,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('control_period', 0.1, 'Sample and zero-order-hold period, s', finite,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('duration', 0.0, 'Sim time to run, s; 0 runs forever', finite,
             read_only=True, floating_point_range=(0.0, math.inf)),
        Spec('real_time_factor', 1.0, 'realtime mode: sim seconds per wall second', finite,
             floating_point_range=(1e-3, 1e3)),
        Spec('lockstep_timeout', 1.0, 'lockstep: wall seconds to wait for a wrench before '
             'stepping with zero torque', finite, floating_point_range=(1e-3, 60.0)),
        Spec('wrench_timeout', 0.5, 'realtime: wall seconds (steady clock) without a command '
             '(wrench, joint_commands or magnetorquer/dipole, by actuation) after which the '
             'held torque drops to zero until the next one, like the command timeouts of '
             "ros2_control's controllers (diff_drive_controller cmd_vel_timeout, also 0.5 s); "
             '0 holds the latest command forever', finite,
             floating_point_range=(0.0, 3600.0)),
        Spec('body_frame_id', 'body', 'frame_id of imu, and the only one accepted on wrench',
             str, read_only=True),
        *sensor_specs(),
        Spec('actuation', 'wrench', 'What drives the body: wrench (the torque of wrench), '
             'motors (joint_commands through the motor model joints, actuator_axes, '
             'actuator_limits; lockstep pairs them by stamp) or magnetorquer '
             '(magnetorquer/dipole m, A·m², body frame, in the true field: τ = m × B; the '
             'field sample goes out on imu/mag) or wheels (joint_commands = motor torques of '
             'reaction wheels about actuator_axes; joint_states out)',
             one_of('wrench', 'motors', 'magnetorquer', 'wheels'), read_only=True),
        *actuator_set_specs('motors: the simulated motors, which may differ from the '
                             "allocator's (a mounting error). "),
        *wheel_specs('wheels: the simulated '),
        *wheel_plant_specs(),
        *field_specs(),
        *space_specs(),
        command_source_spec('command (wrench, joint_commands or magnetorquer/dipole)'),
        *visualization_specs('the simulated body'),
        Spec('visualization_target', 'major', "visualization: the axis drawn as the servo's "
             'target: major (L(1), a positive gain), minor (L(3), a negative one) or none',
             one_of('major', 'minor', 'none'), read_only=True),
    ]


def check_simulator(values: Mapping[str, Any]) -> None:
    """The checks that span several simulator parameters.

    A realtime ``wrench_timeout`` (wall s) shorter than the wall time between two samples
    (each answered by one command) would expire the held torque between every two
    commands: zero torque for part of each period, a loop that looks alive; refused
    rather than warned, since no run wants it. 0 (hold forever) is always accepted.

    Raises:
        ConfigError: with the reason.
    """
    timeout = values['wrench_timeout']
    if values['mode'] != 'realtime' or not timeout:
        return
    rate = values['imu_rate']
    sample = (1.0 / rate if rate else values['control_period']) / values['real_time_factor']
    if timeout < sample:
        raise ConfigError(
            f'wrench_timeout {timeout} s is shorter than the sample period {sample:.6g} s '
            '(wall time: 1/imu_rate or control_period, over real_time_factor): every held '
            'command would expire before the next one comes; use at least the sample '
            'period, or 0 to hold the latest command forever')


def wheel_plant_specs() -> list[Spec]:
    """The simulated wheels' friction and initial speeds (``actuation: wheels``)."""
    return [
        Spec('wheel_friction_coulomb', [0.0], 'wheels: Coulomb friction of each wheel, N·m '
             '(N values or one for all)', non_negatives, read_only=True),
        Spec('wheel_friction_viscous', [0.0], 'wheels: viscous friction of each wheel, '
             'N·m·s', non_negatives, read_only=True),
        Spec('initial_wheel_speeds', [0.0], 'wheels: Ω(0) of each wheel relative to the '
             'body, rad/s', numbers, read_only=True),
    ]


def field_specs() -> list[Spec]:
    """The simulator's geomagnetic field and its magnetometer.

    A tilted dipole along a circular orbit
    (:class:`~msm_ros.environment.geomagnetic.DipoleOrbitField`).
    """
    return [
        Spec('orbit_altitude', 500e3, 'magnetorquer: circular orbit altitude, m', finite,
             read_only=True, floating_point_range=(1e3, 1e8)),
        Spec('orbit_inclination', 51.6, 'magnetorquer: orbit inclination, degrees',
             finite, read_only=True, floating_point_range=(0.0, 180.0)),
        Spec('field_strength', 3.12e-5, 'magnetorquer: equatorial surface field B₀ of the '
             'dipole, T', finite, read_only=True, floating_point_range=(1e-9, 1.0)),
        Spec('dipole_tilt', 9.4, 'magnetorquer: tilt of the dipole axis from the rotation '
             'axis, degrees (0 with inclination 0: a constant field, see docs/actuation.md)',
             finite, read_only=True, floating_point_range=(0.0, 180.0)),
        Spec('mag_noise_std', 0.0, 'Magnetometer white noise per sample and axis, T',
             finite, read_only=True, floating_point_range=(0.0, math.inf)),
        Spec('mag_bias', [0.0, 0.0, 0.0], 'Magnetometer bias, T, sensor frame', vector3,
             read_only=True),
    ]


def _lines(value: list[str] | None) -> list[str]:
    return [str(line) for line in value or ()]  # None: an empty array declared by type


def space_specs() -> list[Spec]:
    """The orbit, the field model and the disturbance torques (docs/physics.md §9–10).

    The defaults: the circular orbit, the dipole, no disturbance
    (:mod:`msm_ros.simulator.space`).
    """
    return [
        Spec('orbit', 'circular', 'circular (orbit_altitude, orbit_inclination) or tle (SGP4 '
             'on the two lines of tle; the inertial frame is then TEME)',
             one_of('circular', 'tle'), read_only=True),
        Spec('tle', STRING_ARRAY, 'orbit tle: the two lines of the two-line element set (69 '
             'characters each, checksums checked)', _lines, read_only=True),
        Spec('epoch', '', 'UTC instant of sim time 0, ISO 8601 (2025-03-20T12:00:00Z); empty '
             '= the TLE epoch (orbit tle) or 2025-01-01T00:00:00Z (circular)', str,
             read_only=True),
        Spec('field_model', 'dipole', 'dipole (the tilted dipole of field_strength, '
             'dipole_tilt) or igrf (IGRF-14 at the orbit position and date, valid 1900-2030)',
             one_of('dipole', 'igrf'), read_only=True),
        Spec('gravity_gradient', False, 'Add the gravity-gradient torque 3μ/r³ r̂ × σ r̂ on '
             'the body (the controller does not know it)', bool, read_only=True),
        Spec('residual_dipole', [0.0, 0.0, 0.0], 'Residual magnetic dipole m_res of the '
             'body, A·m², body frame: the torque m_res × B in the field model', vector3,
             read_only=True),
        Spec('disturbance_torque', [0.0, 0.0, 0.0], 'Constant disturbance torque on the '
             'body, N·m, body frame', vector3, read_only=True),
        Spec('disturbance_torque_std', 0.0, 'White random disturbance torque per axis, '
             'N·m, drawn each sample period and held', finite, read_only=True,
             floating_point_range=(0.0, math.inf)),
    ]


def sensor_specs() -> list[Spec]:
    """Options that make the simulator publish like a real IMU and act like a real actuator."""
    unbounded = (0.0, math.inf)
    return [
        Spec('imu_frame_id', '', 'frame_id of imu; empty = body_frame_id (use another name '
             'when sensor_to_body is not the identity)', str, read_only=True),
        sensor_to_body_spec('simulated IMU'),
        Spec('gyro_noise_std', 0.0, 'Gyro white noise per sample and axis, rad/s',
             finite, read_only=True, floating_point_range=unbounded),
        Spec('gyro_bias', [0.0, 0.0, 0.0], 'Gyro bias, rad/s, sensor frame', vector3,
             read_only=True),
        Spec('gyro_quantization', 0.0, 'Gyro resolution, rad/s per LSB; 0 = exact',
             finite, read_only=True, floating_point_range=unbounded),
        Spec('imu_rate', 0.0, 'realtime: IMU samples per sim second (each one a step with '
             'the torque held); 0 = one per control_period', finite, read_only=True,
             floating_point_range=(0.0, 1e5)),
        Spec('dropout_probability', 0.0, 'realtime: probability that a sample is lost',
             finite, read_only=True, floating_point_range=(0.0, 1.0)),
        Spec('latency', 0.0, 'realtime: transport delay of imu, s (whole IMU periods)',
             finite, read_only=True, floating_point_range=unbounded),
        Spec('seed', 0, 'Seed of the noise and dropout generator', integer,
             read_only=True, integer_range=(0, INT_MAX)),
        Spec('actuator_torque_limit', 0.0, 'Actuator saturation of |τ|, N·m; 0 = none',
             finite, read_only=True, floating_point_range=unbounded),
        Spec('actuator_time_constant', 0.0, 'Actuator first-order lag, s; 0 = none',
             finite, read_only=True, floating_point_range=unbounded),
        Spec('viscous_friction', 0.0, 'Viscous friction c, N·m·s: τ_f = −c ω is added to '
             'the applied torque (breaks H conservation)', finite, read_only=True,
             floating_point_range=unbounded),
    ]
