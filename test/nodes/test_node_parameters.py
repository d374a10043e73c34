# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node parameters: declared with descriptors; bad values rejected with the reason."""

from __future__ import annotations

import math

import pytest
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from msm_ros.errors import ConfigError
from msm_ros.law.casimir import TanhCasimir
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.simulator import SimulatorNode


def test_controller_rejects_bad_values_with_reasons_keeps_old(context):
    node = ControllerNode(context=context)
    try:
        cases = {
            'gain': (math.nan, 'finite'),
            'inertia': ([10.0, -5.0, 1.0], 'positive definite'),
        }
        for name, (value, reason) in cases.items():
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful and reason in result.reason
        asym = [1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        result = node.set_parameters([Parameter('inertia', value=asym)])[0]
        assert not result.successful and 'symmetric' in result.reason
        assert node.params['gain'] == 0.1
        assert list(node.params['inertia'].principal_moments) == [1.0, 5.0, 10.0]
        assert node.set_parameters([Parameter('gain', value=-0.2)])[0].successful
        assert node.params['gain'] == -0.2
    finally:
        node.destroy_node()


def test_controller_refuses_casimir_with_unbounded_torque(context):
    unbounded = [0.0] * 60 + [1.0]  # (L²)⁶⁰ overflows on |L| ≤ I_max·√3·max_angular_rate
    with pytest.raises(ConfigError, match='unbounded on the reachable range'):
        ControllerNode(context=context, parameter_overrides=[
            Parameter('casimir', value='polynomial'),
            Parameter('casimir_coefficients', value=unbounded)])
    node = ControllerNode(context=context)
    try:
        assert node.set_parameters([Parameter('casimir', value='polynomial')])[0].successful
        result = node.set_parameters([Parameter('casimir_coefficients', value=unbounded)])[0]
        assert not result.successful and 'unbounded' in result.reason
        result = node.set_parameters([Parameter('casimir_coefficients',
                                                value=[0.1, math.nan])])[0]
        assert not result.successful and 'finite' in result.reason
        assert node.params['casimir_coefficients'] == [0.1]
        assert node.set_parameters([Parameter('casimir', value='tanh')])[0].successful
        result = node.set_parameters([Parameter('casimir_width', value=0.0)])[0]
        assert not result.successful and '> 0' in result.reason
        law = node.core.law
        assert law.casimir == TanhCasimir(0.1, 1.0, 0.1)
    finally:
        node.destroy_node()


def test_simulator_refuses_to_start_with_a_bad_initial_value(context):
    with pytest.raises(InvalidParameterValueException, match='positive definite'):
        SimulatorNode(context=context,
                      parameter_overrides=[Parameter('inertia', value=[1.0, 0.0, 1.0])])
    with pytest.raises(InvalidParameterValueException, match='lockstep'):
        SimulatorNode(context=context, parameter_overrides=[Parameter('mode', value='fast')])


def test_simulator_structure_parameters_are_read_only(context):
    node = SimulatorNode(context=context)
    try:
        result = node.set_parameters([Parameter('dt', value=0.01)])[0]
        assert not result.successful and 'read-only' in result.reason
        descriptor = node.describe_parameter('control_period')
        assert 's' in descriptor.description and descriptor.read_only
        assert descriptor.floating_point_range[0].from_value > 0.0
    finally:
        node.destroy_node()


def test_simulator_pacing_changes_take_effect_at_run_time(context):
    node = SimulatorNode(context=context, parameter_overrides=[
        Parameter('mode', value='realtime'), Parameter('control_period', value=0.1)])
    try:
        assert node.pacing_timer.timer_period_ns == 100_000_000
        assert node.set_parameters([Parameter('real_time_factor', value=4.0)])[0].successful
        assert node.pacing_timer.timer_period_ns == 25_000_000
        result = node.set_parameters([Parameter('real_time_factor', value=-1.0)])[0]
        assert not result.successful and node.pacing_timer.timer_period_ns == 25_000_000
    finally:
        node.destroy_node()


def test_logger_refuses_bad_drain_period_and_empty_queue(context, tmp_path):
    from msm_ros.nodes.logger import LoggerNode
    for name, bad in (('drain_period', 0.0), ('drain_period', 5.0), ('queue_depth', 0)):
        with pytest.raises(InvalidParameterValueException):
            LoggerNode(context=context, parameter_overrides=[
                Parameter('output', value=str(tmp_path / 'x.mcap')),
                Parameter(name, value=bad)])
    node = LoggerNode(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'y.mcap'))])
    try:
        descriptor = node.describe_parameter('drain_period')
        assert descriptor.read_only and descriptor.floating_point_range[0].to_value == 1.0
    finally:
        node.destroy_node()


def test_ros_param_describe_shows_the_ranges(context):
    node = ControllerNode(context=context)
    try:
        [limit] = node.describe_parameter('torque_limit').floating_point_range
        assert (limit.from_value, limit.to_value) == (0.0, math.inf)
        [depth] = node.describe_parameter('imu_qos_depth').integer_range
        assert (depth.from_value, depth.to_value) == (1, 1000)
        [samples] = node.describe_parameter('rest_bias_samples').integer_range
        assert samples.from_value == 1
        result = node.set_parameters([Parameter('rest_bias_samples', value=0)])[0]
        assert not result.successful and 'out of range' in result.reason
    finally:
        node.destroy_node()
    simulator = SimulatorNode(context=context)
    try:
        [seed] = simulator.describe_parameter('seed').integer_range
        assert seed.from_value == 0
    finally:
        simulator.destroy_node()


def test_integers_given_for_real_parameters_are_taken_as_floats(context):
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('gain', value=1), Parameter('gyro_bias', value=[0, 0, 1]),
        Parameter('torque_limit', value=0)])
    try:
        assert node.params['gain'] == 1.0 and isinstance(node.params['gain'], float)
        assert node.params['gyro_bias'] == [0.0, 0.0, 1.0]
        assert node.params['torque_limit'] == 0.0
        result = node.set_parameters([Parameter('gain', value='fast')])[0]
        assert not result.successful and result.reason.startswith('gain: ')
        assert node.params['gain'] == 1.0
    finally:
        node.destroy_node()


@pytest.mark.dds
def test_a_reader_matched_late_gets_the_values_in_force_before_the_first_change(context):
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from msm_ros.nodes.parameters import PARAMETERS_QOS
    from msm_ros.nodes.runtime import spin_until
    from msm_ros.servo.spec import parameters_from_json
    controller = ControllerNode(context=context)  # its first record went out to no one
    reader = rclpy.create_node('late_reader', context=context)
    records: list[tuple[dict, set[str]]] = []
    reader.create_subscription(String, '/msm_controller/parameters',
                               lambda m: records.append(parameters_from_json(m.data)[:2]),
                               PARAMETERS_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(reader)  # not the controller: no timer of its own announces meanwhile
    try:
        assert spin_until(executor, lambda: controller.records.publisher
                          .get_subscription_count() > 0, 10.0)
        assert controller.set_parameters([Parameter('gain', value=-0.2)])[0].successful
        assert spin_until(executor, lambda: len(records) >= 2, 10.0)
        assert [values['gain'] for values, _ in records] == [0.1, -0.2]
        assert records[1][1] == {'gain'} and records[0][1] >= {'gain', 'inertia'}  # all: the first
    finally:
        executor.shutdown()
        reader.destroy_node()
        controller.destroy_node()
