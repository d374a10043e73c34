# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes' parameter specs and their parser (msm_ros.servo.spec), no rclpy."""

from __future__ import annotations

import math

import pytest

from msm_ros.allocator.parameters import allocator_specs
from msm_ros.bag.parameters import logger_specs
from msm_ros.bag.writer import COMPRESSIONS
from msm_ros.controller.parameters import controller_specs
from msm_ros.errors import ConfigError
from msm_ros.servo.spec import STRING_ARRAY, parameters_from_json, parameters_json, parse_parameters
from msm_ros.simulator.parameters import simulator_specs

ALL = {'controller': controller_specs, 'simulator': simulator_specs, 'logger': logger_specs,
       'allocator': allocator_specs}
#: Numbers without a natural range: any sign, or a vector.
UNBOUNDED = {'gain'}


@pytest.mark.parametrize('node', ALL)
def test_natural_ranges_are_declared_and_enforced_by_parsers(node):
    for spec in ALL[node]():
        default = spec.default
        if isinstance(default, bool) or not isinstance(default, (int, float)) \
                or spec.name in UNBOUNDED:
            continue
        bounds = spec.integer_range if isinstance(default, int) else spec.floating_point_range
        assert bounds is not None, f'{node} {spec.name} has no range'
        low, high = bounds
        assert low <= default <= high and spec.check(default) == default, spec.name
        step = 1 if isinstance(default, int) else 1e-9 * max(1.0, abs(low))
        with pytest.raises(ValueError):
            spec.check(low - step)
        if math.isfinite(high) and high < 2 ** 62:
            with pytest.raises(ValueError):
                spec.check(high + (1 if isinstance(default, int) else 1e-6 * high))


def test_parse_parameters_parses_overrides_naming_bad_ones():
    values = parse_parameters(controller_specs(), {'gain': -0.2, 'inertia': [3.0, 2.0, 1.0]})
    assert values['gain'] == -0.2 and values['torque_limit'] == 0.0
    assert list(values['inertia'].principal_moments) == [1.0, 2.0, 3.0]
    assert values['sensor_to_body'].identity
    with pytest.raises(ConfigError, match='torque_limit: must be >= 0'):
        parse_parameters(controller_specs(), {'torque_limit': -1.0})
    with pytest.raises(ConfigError, match='imu_qos_depth: must be in \\[1, 1000\\]'):
        parse_parameters(controller_specs(), {'imu_qos_depth': 0})
    with pytest.raises(ConfigError, match='unknown parameter gian'):
        parse_parameters(controller_specs(), {'gian': 0.1})
    assert parse_parameters(logger_specs())['topics'] == []


def test_the_inertia_spec_is_shared_and_read_only_in_simulator():
    controller = {s.name: s for s in controller_specs()}['inertia']
    simulator = {s.name: s for s in simulator_specs()}['inertia']
    assert controller.parse == simulator.parse and simulator.read_only


def test_the_logger_knows_the_writer_s_compressions():
    from msm_ros.bag.writer import COMPRESSIONS as WRITER
    assert set(COMPRESSIONS) == set(WRITER)


def test_the_logger_topics_default_to_a_string_array():
    assert {s.name: s for s in logger_specs()}['topics'].default == STRING_ARRAY


def test_parameters_record_round_trips_raw_values_with_inf():
    raw = {'torque_limit': math.inf, 'inertia': (1.0, 2.0, 3.0), 'imu_frame_id': 'imu'}
    values, changed, after = parameters_from_json(parameters_json(
        raw, {'torque_limit'}, node='/c', after_stamp_ns=5))
    assert values == {'torque_limit': math.inf, 'inertia': [1.0, 2.0, 3.0],
                      'imu_frame_id': 'imu'}
    assert changed == {'torque_limit'} and after == 5
    with pytest.raises(ConfigError, match='not a parameters record'):
        parameters_from_json('{"node": "/c"}')
