# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of ``allocator`` (executable ``msm_allocator``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from msm_ros.servo.allocation import actuator_config
from msm_ros.servo.spec import (
    EmptyArray,
    Spec,
    actuator_set_specs,
    booleans,
    command_source_spec,
    finite,
    inertia_spec,
    numbers,
    one_of,
    positive,
    sensor_to_body_spec,
)
from msm_ros.servo.wheels import wheel_specs

__all__ = ['allocator_specs', 'check_allocator']


def allocator_specs() -> list[Spec]:
    """The parameters of ``allocator`` (executable ``msm_allocator``).

    N actuators named by ``joints`` (:mod:`msm_ros.allocator.core`).
    """
    return [
        *actuator_set_specs('', 'saturation scales all commands by one factor (τ·ω = 0 '
                             'kept)'),
        Spec('available', EmptyArray('BOOL_ARRAY'), 'N booleans, false = failed actuator '
             '(dropped, the others re-allocated on the next wrench); empty = all available',
             booleans),
        Spec('body_frame_id', 'body', 'frame_id expected on wrench (others are ignored, '
             'counted); empty accepts any', str, read_only=True),
        Spec('diagnostics_period', 1.0, '/diagnostics period, s', finite, read_only=True,
             floating_point_range=(0.01, 60.0)),
        command_source_spec('wrench'),
        Spec('actuator_type', 'torque', 'torque (the actuators put A u on the body) or wheels '
             '(reaction wheels about actuator_axes: u = motor torques, with the gyroscopic '
             'coupling cancelled; needs joint_states and imu)', one_of('torque', 'wheels'),
             read_only=True),
        *wheel_specs('wheels: the allocator\'s model of the '),
        Spec('wheel_speed_bias', [0.0], 'wheels: the speeds Ω, rad/s, the null-space term '
             'drives the wheels toward (N > 3; N values or one), with no body torque',
             numbers, read_only=True),
        Spec('wheel_bias_gain', 0.1, 'wheels: rate of the null-space speed management, 1/s; '
             '0 = off', finite, read_only=True, floating_point_range=(0.0, 100.0)),
        Spec('wheel_state_timeout', 0.5, 'wheels: steady-clock s after which the latest '
             'joint_states or imu is stale (zero commands, counted); 0 = never',
             finite, read_only=True, floating_point_range=(0.0, 3600.0)),
        Spec('control_period', 0.1, 'wheels: the hold period, s (the horizon of the speed '
             'limit and of the workless hold)', positive, read_only=True,
             floating_point_range=(1e-6, 10.0)),
        inertia_spec('body frame (wheels: the workless hold prediction)', read_only=True),
        sensor_to_body_spec('IMU (wheels: ω of imu into the body frame)'),
    ]


def check_allocator(values: Mapping[str, Any]) -> None:
    """The checks that span several allocator parameters (``joints`` and what counts them).

    ``actuator_axes``, ``actuator_limits`` and ``available`` against ``joints``.

    Raises:
        ConfigError: with the reason.
    """
    actuator_config(values)
