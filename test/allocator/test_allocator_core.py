# SPDX-License-Identifier: Apache-2.0
"""The allocator node's pure core (msm_ros.allocator.core): parameters that must agree,
bad wrenches counted with a reason, run-time availability and the diagnostics content."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msm_ros.allocator.core import AllocatorCore, Fault, actuator_config
from msm_ros.allocator.parameters import allocator_specs
from msm_ros.errors import ConfigError
from msm_ros.servo.core import Level
from msm_ros.servo.spec import parse_parameters

C, S = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
PYRAMID = {'joints': ['w1', 'w2', 'w3', 'w4'],
           'actuator_axes': [C, 0.0, -C, 0.0, 0.0, C, 0.0, -C, S, S, S, S],
           'actuator_limits': [0.2]}
AXES = np.array(PYRAMID['actuator_axes']).reshape(3, 4)


def stage(**overrides) -> AllocatorCore:
    return AllocatorCore(parse_parameters(allocator_specs(), {**PYRAMID, **overrides}))


def test_commands_deliver_the_wrench_torque_in_joints_order():
    torque = (0.03, -0.02, 0.05)
    reply = stage().on_wrench('body', torque, now=0.0)
    assert reply.fault is None and len(reply.commands) == 4
    np.testing.assert_allclose(AXES @ np.array(reply.commands), torque, rtol=0.0, atol=1e-15)
    # minimum norm: u = Aᵀ(AAᵀ)⁻¹τ (the Lagrange conditions), independent of the pseudo-inverse
    np.testing.assert_allclose(reply.commands, AXES.T @ np.linalg.solve(AXES @ AXES.T, torque),
                               rtol=0.0, atol=1e-15)


def test_the_default_is_three_unit_motors_on_the_body_axes():
    reply = AllocatorCore(parse_parameters(allocator_specs())).on_wrench(
        'body', (0.1, -0.2, 0.3), now=0.0)
    assert reply.commands == pytest.approx((0.1, -0.2, 0.3), abs=1e-15)


@pytest.mark.parametrize('torque', [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0)])
def test_a_non_finite_wrench_commands_zero_with_a_counted_reason(torque):
    allocation = stage()
    reply = allocation.on_wrench('body', torque, now=0.0)
    assert reply.fault is Fault.NON_FINITE and reply.commands == (0.0,) * 4
    assert 'non-finite' in reply.log and allocation.counts[Fault.NON_FINITE] == 1
    level, message, values = allocation.diagnostics(1.0)
    assert level is Level.WARN and 'non_finite 1' in message
    assert dict(values)['rejected non_finite'] == '1'


def test_a_wrench_in_another_frame_is_ignored_and_counted():
    allocation = stage()
    reply = allocation.on_wrench('camera', (0.01, 0.0, 0.0), now=0.0)
    assert reply.commands is None and reply.fault is Fault.WRONG_FRAME and "'camera'" in reply.log
    assert allocation.counts[Fault.WRONG_FRAME] == 1
    assert stage(body_frame_id='').on_wrench('camera', (0.01, 0.0, 0.0), now=0.0).fault is None


def test_log_lines_are_throttled_but_every_fault_is_counted():
    allocation = stage()
    logs = [allocation.on_wrench('body', (math.nan, 0.0, 0.0), now=t).log for t in (0.0, 1.0, 6.0)]
    assert [log is not None for log in logs] == [True, False, True]
    assert '3 so far' in logs[2]


def test_saturation_keeps_commands_in_bounds_and_torque_parallel():
    allocation = stage()
    torque = np.array((0.4, -0.3, 0.9))  # far beyond the 0.2 bound on each of the four
    reply = allocation.on_wrench('body', torque, now=0.0)
    commands = np.array(reply.commands)
    assert np.all(np.abs(commands) <= 0.2) and np.isclose(np.max(np.abs(commands)), 0.2)
    delivered = AXES @ commands
    np.testing.assert_allclose(np.cross(delivered, torque), 0.0, atol=1e-15)
    values = dict(allocation.diagnostics(1.0)[2])
    assert 0.0 < float(values['saturation factor']) < 1.0
    assert float(values['unallocated torque max [N m]']) == pytest.approx(
        np.linalg.norm(torque - delivered), rel=1e-6)
    assert max(float(values[f'utilisation w{i}']) for i in range(1, 5)) == pytest.approx(1.0)


def test_a_new_availability_is_used_from_the_next_wrench_on():
    allocation = stage()
    torque = (0.03, -0.02, 0.05)
    values = parse_parameters(allocator_specs(), {**PYRAMID, 'available': [True, False, True,
                                                                          True]})
    assert allocation.check(values) is None
    allocation.configure(values)
    commands = np.array(allocation.on_wrench('body', torque, now=0.0).commands)
    assert commands[1] == 0.0
    np.testing.assert_allclose(AXES @ commands, torque, rtol=0.0, atol=1e-15)
    level, message, report = allocation.diagnostics(1.0)
    assert level is Level.WARN and 'unavailable: w2' in message
    assert dict(report)['unavailable'] == 'w2' and dict(report)['rank'] == '3'


def test_no_available_actuator_commands_zero_and_reports_error():
    allocation = stage(available=[False] * 4)
    reply = allocation.on_wrench('body', (0.01, 0.0, 0.0), now=0.0)
    assert reply.fault is Fault.NO_ACTUATOR and reply.commands == (0.0,) * 4
    level, message, _ = allocation.diagnostics(1.0)
    assert level is Level.ERROR and 'rank 0' in message


def test_availability_of_wrong_length_is_refused_naming_counts():
    allocation = stage()
    values = parse_parameters(allocator_specs(), {**PYRAMID, 'available': [True, False]})
    reason = allocation.check(values)
    assert reason is not None and 'available needs 4' in reason and 'got 2' in reason


@pytest.mark.parametrize('overrides, match', [
    ({'actuator_axes': [1.0, 0.0, 0.0]}, r'needs 3 × 4 numbers'),
    ({'actuator_limits': [0.1, 0.2]}, 'actuator_limits needs 4'),
    ({'actuator_axes': [0.0] * 12}, 'zero'),
])
def test_parameters_that_disagree_stop_the_start_with_the_reason(overrides, match):
    with pytest.raises(ConfigError, match=match):
        actuator_config(parse_parameters(allocator_specs(), {**PYRAMID, **overrides}))


@pytest.mark.parametrize('name, value, match', [
    ('joints', ['a', 'a'], 'distinct'),
    ('joints', [], 'one or more'),
    ('actuator_limits', [0.1, -1.0], '> 0'),
    ('actuator_axes', [math.nan] * 3, 'finite'),
])
def test_a_bad_value_is_refused_by_its_parser_naming_it(name, value, match):
    with pytest.raises(ConfigError, match=f'{name}: .*{match}'):
        parse_parameters(allocator_specs(), {name: value})


def test_malformed_bytes_are_ignored_and_counted():
    allocation = stage()
    reply = allocation.malformed('9 bytes, fewer than 16', now=0.0)
    assert reply.commands is None and reply.fault is Fault.MALFORMED and '9 bytes' in reply.log
    assert dict(allocation.diagnostics(1.0)[2])['rejected malformed'] == '1'
