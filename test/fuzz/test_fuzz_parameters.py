# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Every declared parameter of every node set to generated values through the node's
set-parameters path (rclpy ``Node.set_parameters`` / ``set_parameters_atomically``
in-process: the same callbacks as the ``~/set_parameters`` services).

The parameters are enumerated from the Specs of :mod:`msm_ros.servo.spec`, so a new
parameter is fuzzed without a change here. Values of every parameter type (bool, integer,
double with NaN/±inf/huge/subnormal, unicode strings, byte, bool, integer, double and string
arrays, empty arrays of each, wrong lengths): the node never raises; a set is either accepted
and the node's state is then valid (the next sample gives a finite, in-limit command) or
refused with a reason naming the parameter (rclpy's own type check says "Wrong parameter
type" in the result of that very parameter) and the old value kept; a read-only parameter is
always refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.parameter import Parameter

from msm_ros.allocator.parameters import allocator_specs
from msm_ros.bag.parameters import logger_specs
from msm_ros.controller.core import Action
from msm_ros.controller.parameters import controller_specs
from msm_ros.servo.spec import EmptyArray
from msm_ros.simulator.parameters import simulator_specs
from support.fuzz import count_case

pytestmark = pytest.mark.dds

SPECIAL = [0.0, -0.0, 5e-324, 1e-300, 1e300, -1e300, 1.7976931348623157e308, math.nan,
           math.inf, -math.inf, 1e-3, 0.5, 1.0, 10.0, 100.0, 1e4]
doubles = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True) | \
    st.sampled_from(SPECIAL)
integers = st.integers(-2 ** 63, 2 ** 63 - 1) | st.integers(-3, 1001)
texts = st.text(st.characters(blacklist_categories=('Cs',)), max_size=16) | \
    st.sampled_from(['', 'body', 'torque', 'magnetorquer', 'tanh', 'polynomial', 'reliable',
                     'best_effort', 'realtime', 'canonical', 'motors', 'zstd', 'none'])
EMPTY = [Parameter.Type.BOOL_ARRAY, Parameter.Type.INTEGER_ARRAY, Parameter.Type.DOUBLE_ARRAY,
         Parameter.Type.STRING_ARRAY, Parameter.Type.BYTE_ARRAY]


def _of_length(elements):
    return st.integers(0, 12).flatmap(lambda n: st.lists(elements, min_size=n, max_size=n)) | \
        st.lists(elements, min_size=1, max_size=4)


#: (type or None for "infer from the value", value)
values = st.one_of(
    st.tuples(st.none(), st.booleans()),
    st.tuples(st.none(), integers),
    st.tuples(st.none(), doubles),
    st.tuples(st.none(), texts),
    st.tuples(st.none(), _of_length(st.booleans())),
    st.tuples(st.none(), _of_length(integers)),
    st.tuples(st.none(), _of_length(doubles)),
    st.tuples(st.none(), _of_length(st.floats(0.1, 20.0))),  # plausible vectors, matrices
    st.tuples(st.none(), _of_length(texts)),
    st.tuples(st.none(), st.lists(st.binary(min_size=1, max_size=1), min_size=1, max_size=4)),
    st.tuples(st.sampled_from(EMPTY), st.just([])),
)


def plausible(spec):
    """(None, value) near the default of ``spec``, of its type: sets that may be accepted."""
    default = spec.default
    if isinstance(default, EmptyArray):
        return st.tuples(st.none(), st.integers(0, 4).flatmap(
            lambda n: st.lists(st.booleans(), min_size=n, max_size=n)))
    if isinstance(default, bool):
        return st.tuples(st.none(), st.booleans())
    if isinstance(default, int):
        return st.tuples(st.none(), st.integers(0, 2 * default + 10))
    if isinstance(default, float):
        return st.tuples(st.none(), st.floats(0.0, max(2.0 * abs(default), 1.0))
                         | st.floats(-1.0, 1.0) | st.sampled_from([0.0, math.inf]))
    if isinstance(default, str):
        choices = [c.strip() for c in spec.constraints.split('|') if c.strip()]
        return st.tuples(st.none(), st.sampled_from([default, *choices]))
    if all(isinstance(v, str) for v in default):
        return st.tuples(st.none(), st.permutations(default))
    return st.tuples(st.none(), st.lists(st.floats(-2.0, 20.0), min_size=len(default),
                                         max_size=len(default)))


def _parameter(name: str, kind, value) -> Parameter:
    return Parameter(name, kind, value) if kind is not None else Parameter(name, value=value)


def _fuzz(node, specs, valid, test: str) -> None:
    """Set generated values on ``node`` one by one and atomically; after each set check the
    rules of the module docstring and ``valid()``, the node's state."""
    by_name = {spec.name: spec for spec in specs}
    names = sorted(by_name)
    accepted = [0]

    writable = [name for name in names if not by_name[name].read_only]
    chosen = st.sampled_from(names) | st.sampled_from(writable or names)  # writable often
    one = chosen.flatmap(
        lambda name: st.tuples(st.just(name), st.booleans().flatmap(  # half near the default
            lambda near: plausible(by_name[name]) if near else values)))

    @given(st.lists(one, min_size=1, max_size=3), st.booleans())
    def run(sets, atomically) -> None:
        count_case(test)
        parameters = [_parameter(name, kind, value) for name, (kind, value) in sets]
        before = dict(node.params.values)
        if atomically:
            results = [node.set_parameters_atomically(parameters)]
            groups = [parameters]
        else:
            results = node.set_parameters(parameters)
            groups = [[p] for p in parameters]
        for group, result in zip(groups, results, strict=True):
            read_only = [p.name for p in group if by_name[p.name].read_only]
            if read_only:
                assert not result.successful
            if result.successful:
                accepted[0] += 1
                continue
            named = any(p.name in result.reason for p in group)
            assert named or result.reason.startswith('Wrong parameter type'), result.reason
        if atomically and not results[0].successful:  # nothing of a refused set is applied
            assert all(node.params.values[k] is v for k, v in before.items())
        valid()

    run()
    if any(not spec.read_only for spec in specs):  # the state checks above did run
        assert accepted[0] > 0
    print(f'{test}: {accepted[0]} sets accepted')


def test_any_controller_parameter_value_keeps_a_valid_servo(context) -> None:
    from msm_ros.nodes.controller import ControllerNode
    node = ControllerNode(context=context)
    stamp = [0]

    def valid() -> None:
        pipeline, values = node.core, node.params.values
        stamp[0] += 100_000_000
        scale = min(1.0, 0.9 * values['max_angular_rate'] / 0.5)  # a plausible sample
        reply = pipeline.on_sample(stamp[0], values['imu_frame_id'],
                                   (0.3 * scale, -0.2 * scale, 0.5 * scale), now=stamp[0] / 1e9)
        assert reply.action is Action.PUBLISH, reply
        assert all(map(math.isfinite, reply.torque))
        limit = values['torque_limit']
        if 0.0 < limit < math.inf:
            assert math.sqrt(sum(t * t for t in reply.torque)) <= limit * (1.0 + 1e-9)
        for name in values:  # what the node runs with is what it reports
            assert node.params.raw[name] == node.get_parameter(name).value or \
                _same(node.params.raw[name], node.get_parameter(name).value), name

    try:
        _fuzz(node, controller_specs(), valid, 'controller parameters')
    finally:
        node.destroy_node()


def _same(a, b) -> bool:
    return np.array_equal(np.asarray(a, dtype=object), np.asarray(b, dtype=object))


def test_any_simulator_parameter_value_keeps_a_valid_simulator(context) -> None:
    from msm_ros.nodes.simulator import SimulatorNode
    node = SimulatorNode(context=context, log_summary=False)

    def valid() -> None:
        values = node.params.values
        assert node.lockstep.timeout == values['lockstep_timeout'] > 0.0
        assert node.pacing_timer.timer_period_ns > 0
        node.core.step(node.core.take_command('body', (0.01, 0.0, 0.0))[0])
        assert np.all(np.isfinite(node.core.plant.momentum))

    try:
        _fuzz(node, simulator_specs(), valid, 'simulator parameters')
    finally:
        node.destroy_node()


def test_any_allocator_parameter_value_keeps_commands_limited(context) -> None:
    from msm_ros.nodes.allocator import AllocatorNode
    node = AllocatorNode(context=context)

    def valid() -> None:
        stage = node.core
        assert len(stage.config.available) == len(stage.joints)
        reply = stage.on_wrench('body', (0.5, -2.0, 0.25), now=0.0)
        commands = np.array(reply.commands)
        assert np.all(np.isfinite(commands))
        assert np.all(np.abs(commands) <= stage.config.actuators.limits)

    try:
        _fuzz(node, allocator_specs(), valid, 'allocator parameters')
    finally:
        node.destroy_node()


def test_every_logger_parameter_is_read_only_whatever_value(context, tmp_path) -> None:
    from msm_ros.nodes.logger import LoggerNode
    node = LoggerNode(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'fuzz.mcap'))])
    specs = logger_specs()
    assert all(spec.read_only for spec in specs)  # so every set below must be refused
    start = dict(node.params.values)

    def valid() -> None:
        assert node.params.values == start and node.recorder.failure is None

    try:
        _fuzz(node, specs, valid, 'logger parameters')
    finally:
        node.destroy_node()


def test_a_boolean_is_not_taken_for_a_number() -> None:
    """Found by the fuzzing above: ``gain:=true`` was taken as 1.0 s (Python's bool is an
    int), ``gyro_bias:=[true, false, true]`` as [1, 0, 1] rad/s."""
    specs = {spec.name: spec for spec in controller_specs()}
    for name, value in (('gain', True), ('gyro_bias', [True, False, True]),
                        ('torque_limit', False)):
        with pytest.raises(ValueError, match='must be a number'):
            specs[name].check(value)
    assert specs['gain'].check(1) == 1.0  # an integer still is one


def test_the_specs_enumerate_every_declared_parameter(context) -> None:
    """The fuzzing covers what the nodes declare: each node's declared parameters (beyond
    rclpy's own use_sim_time) are exactly its Specs and ``managed``, the shell's own."""
    from msm_ros.nodes.allocator import AllocatorNode
    from msm_ros.nodes.controller import ControllerNode
    from msm_ros.servo.spec import MANAGED
    for make, specs in ((ControllerNode, [*controller_specs(), MANAGED]),
                        (AllocatorNode, [*allocator_specs(), MANAGED])):
        node = make(context=context)
        try:
            declared = set(node._parameters) - {'use_sim_time', 'start_type_description_service'}
            assert declared == {spec.name for spec in specs}
        finally:
            node.destroy_node()
