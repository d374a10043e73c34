# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of ``allocator`` (executable ``msm_allocator``)."""

from __future__ import annotations

from msm_ros.servo.spec import (
    EmptyArray,
    Spec,
    actuator_set_specs,
    booleans,
    command_source_spec,
    finite,
)

__all__ = ['allocator_specs']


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
    ]
