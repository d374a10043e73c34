# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of ``msm_controller``: specs, and the checks that span several of them."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from msm_ros.law.casimir import FORMS, Casimir, check_bounded, make_casimir
from msm_ros.servo.spec import (
    INT_MAX,
    QOS_DEPTH,
    RELIABILITY,
    Spec,
    command_source_spec,
    finite,
    inertia_spec,
    integer,
    limit,
    numbers,
    one_of,
    positive,
    sensor_to_body_spec,
    vector3,
    visualization_specs,
)

__all__ = ['controller_specs', 'controller_casimir', 'check_controller']


def controller_specs() -> list[Spec]:
    """The parameters of ``msm_controller`` (:mod:`msm_ros.controller.core`)."""
    return [*_law_specs(), *_input_specs(), *_output_specs(), *_actuation_specs(),
            *visualization_specs('the body as its imu reports it (a real body: orientation '
                                 'and ω of each sample, L = σω, the torque answered)')]


def _law_specs() -> list[Spec]:
    """The body model, the Casimir and the hold."""
    return [
        inertia_spec('frame inertia_frame'),
        Spec('inertia_frame', 'body', 'Frame inertia is given in: body, or sensor (rotated '
             'to the body frame with sensor_to_body)', one_of('body', 'sensor'),
             read_only=True),
        Spec('gain', 0.1, "The paper's 2kC'(L²), s: > 0 aligns L with the major principal "
             'axis, < 0 with the minor one (casimir constant); the amplitude of 2kC\' '
             '(casimir tanh)', finite),
        Spec('casimir', 'constant', "Form of the Casimir C(L²) whose 2kC'(L²) the torque "
             'uses (msm_ros.law.casimir): constant (= gain), polynomial '
             "(2kC' = Σ casimir_coefficients[i]·(L²)ⁱ) or tanh (2kC' = gain·tanh((L_ref² − "
             'L²)/(2 L_ref w)), L_ref = casimir_reference_momentum, w = casimir_width)',
             one_of(*FORMS)),
        Spec('casimir_coefficients', [0.1], "casimir polynomial: cᵢ of 2kC'(L²) = Σ cᵢ "
             '(L²)ⁱ, lowest power first, in s/(N·m·s)²ⁱ', numbers),
        Spec('casimir_reference_momentum', 1.0, "casimir tanh: L_ref, the |L| where 2kC' "
             'changes sign (gain > 0 attracts |L| there), N·m·s', positive,
             floating_point_range=(0.0, math.inf)),
        Spec('casimir_width', 0.1, "casimir tanh: w, the |L| half-width of 2kC\'s sign "
             'change, N·m·s', positive, floating_point_range=(0.0, math.inf)),
        Spec('energy_conserving_hold', False, 'Project τ so that, held for hold_period, it '
             'does no work on the predicted body (msm_ros.law.sampled_data): no '
             'sampled-data H drift', bool),
        Spec('hold_period', 0.0, 'Hold interval the wrench is applied for, s (the simulator '
             'control_period); 0 = from the stamps: the interval since the previous sample '
             '(none for the first one of a stream)', finite,
             floating_point_range=(0.0, 10.0)),
        Spec('hold_step', 0.0, 'Integration step of the hold prediction, s (the simulator '
             'dt for an exact match); 0 = one step per hold period', finite,
             floating_point_range=(0.0, 10.0)),
    ]


def _input_specs() -> list[Spec]:
    """The IMU sample: frames, bias, filter, limits and the watchdog."""
    return [
        Spec('imu_frame_id', 'body', 'frame_id expected on imu (the sensor frame); empty '
             'accepts any', str, read_only=True),
        Spec('body_frame_id', 'body', 'frame_id of the published wrench', str, read_only=True),
        sensor_to_body_spec('IMU'),
        Spec('gyro_bias', [0.0, 0.0, 0.0], 'Gyro bias subtracted from ω, rad/s, sensor frame',
             vector3),
        Spec('estimate_bias_at_rest', False, 'When set (at start-up or later) the body is '
             'known to be at rest: average rest_bias_samples samples into gyro bias, '
             'publishing zero torque meanwhile', bool),
        Spec('rest_bias_samples', 200, 'Samples averaged by estimate_bias_at_rest', integer,
             integer_range=(1, INT_MAX)),
        Spec('lowpass_cutoff_hz', 0.0, 'First-order low-pass cutoff on ω, Hz; 0 = off. Adds '
             'a delay ≈ 1/(2π f_c) s', finite, floating_point_range=(0.0, 1e4)),
        Spec('torque_limit', 0.0, '|τ| limit, N·m, applied by scaling the norm (τ·ω = 0 '
             'kept); 0 or inf = off', limit, floating_point_range=(0.0, math.inf)),
        Spec('slew_rate_limit', 0.0, '|dτ/dt| limit, N·m/s; 0 or inf = off', limit,
             floating_point_range=(0.0, math.inf)),
        Spec('imu_timeout', 0.5, 'Watchdog: no imu for this long (s) publishes zero torque '
             'once', finite, floating_point_range=(1e-3, 60.0)),
        Spec('max_angular_rate', 100.0, 'Largest plausible |ω| component, rad/s; larger '
             'samples are rejected', finite, floating_point_range=(1e-3, 1e4)),
    ]


def _output_specs() -> list[Spec]:
    """QoS of imu and wrench, and the diagnostics period."""
    return [
        Spec('imu_qos_reliability', 'best_effort', 'imu subscription reliability '
             '(sensor-data QoS by default)', RELIABILITY, read_only=True),
        Spec('imu_qos_depth', 5, 'imu subscription keep-last depth', integer,
             read_only=True, integer_range=QOS_DEPTH),
        Spec('wrench_qos_reliability', 'reliable', 'wrench publisher reliability',
             RELIABILITY, read_only=True),
        Spec('wrench_qos_depth', 10, 'wrench publisher keep-last depth',
             integer, read_only=True, integer_range=QOS_DEPTH),
        Spec('wrench_subscribers', 0, 'Answer no imu sample until the wrench publisher has '
             'matched this many subscriptions (e.g. 2: the simulator or actuator and '
             'msm_logger), so no command goes out that a recorder discovering a (restarted) '
             'controller later than the plant would miss; 0 answers at once',
             integer, integer_range=(0, 1000)),
        Spec('diagnostics_period', 1.0, '/diagnostics period, s', finite, read_only=True,
             floating_point_range=(0.01, 60.0)),
    ]


def _actuation_specs() -> list[Spec]:
    """Torque or magnetorquer, and who may command."""
    return [
        Spec('actuation', 'torque', 'torque (publish the MSM torque on wrench) or '
             'magnetorquer (also subscribe imu/mag, tesla, frame imu_frame_id, and publish '
             'magnetorquer/dipole, A·m², body frame: the workless projection of the torque '
             'on B × ω; wrench then carries m × B_measured)', one_of('torque', 'magnetorquer'),
             read_only=True),
        Spec('dipole_limit', 0.0, 'magnetorquer: bound on each body-axis dipole component, '
             'A·m², applied by one common factor (the torque keeps its direction); 0 or inf '
             '= off', limit, floating_point_range=(0.0, math.inf)),
        Spec('bdot_gain', 0.0, 'magnetorquer: > 0 commands B-dot detumbling m = −k dB/dt '
             'instead of the MSM, k in A·m²·s/T, dB/dt from successive imu/mag samples (body '
             'frame), for comparison: it dissipates H; 0 = the MSM', finite,
             floating_point_range=(0.0, math.inf)),
        command_source_spec('imu (and imu/mag)'),
    ]


def controller_casimir(values: Mapping[str, Any]) -> Casimir:
    """The Casimir of parsed controller parameters, checked to keep τ_servo bounded.

    Bounded on what the input guard lets through: |ω| ≤ √3·max_angular_rate, |L| ≤ I_max·|ω|.

    Raises:
        ConfigError: with the reason (an unusable coefficient, an unbounded torque).
    """
    casimir = make_casimir(values['casimir'], gain=values['gain'],
                           coefficients=values['casimir_coefficients'],
                           reference_momentum=values['casimir_reference_momentum'],
                           width=values['casimir_width'])
    rate = math.sqrt(3.0) * values['max_angular_rate']
    check_bounded(casimir, float(values['inertia'].principal_moments[-1]) * rate, rate)
    return casimir


def check_controller(values: Mapping[str, Any]) -> None:
    """The checks that span several controller parameters (:func:`controller_casimir`).

    Raises:
        ConfigError: with the reason.
    """
    controller_casimir(values)
