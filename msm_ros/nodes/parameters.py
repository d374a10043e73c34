# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node parameters declared from the pure specs (:mod:`msm_ros.servo.spec`).

:class:`ParameterSet` declares each :class:`~msm_ros.servo.spec.Spec` with a
ParameterDescriptor (description, read-only, constraints, FloatingPointRange/IntegerRange)
and keeps the parsed values. The same parser guards the initial value (params file,
``-p``) and every later change, so a bad value fails at start-up or comes back in
``SetParametersResult.reason``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from msm_ros.errors import ConfigError
from msm_ros.servo.spec import EmptyArray, Spec, parameters_json

__all__ = ['ParameterSet', 'ParameterRecords', 'descriptor', 'PARAMETERS_QOS']

#: QoS of ``~/parameters``. Not transient local: with rmw_fastrtps in one process (msm_graph)
#: such a writer at times delivers nothing at all; a new subscriber gets the latest record
#: re-sent instead (:meth:`ParameterRecords.announce`; the EventsExecutor serves no matched
#: events).
PARAMETERS_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def descriptor(spec: Spec) -> ParameterDescriptor:
    """The ParameterDescriptor of ``spec``: what ``ros2 param describe`` shows."""
    out = ParameterDescriptor(name=spec.name, description=spec.description,
                              read_only=spec.read_only,
                              additional_constraints=spec.constraints,
                              dynamic_typing=_is_real(spec.default))
    if spec.floating_point_range is not None:
        low, high = spec.floating_point_range
        out.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                       to_value=float(high), step=0.0)]
    if spec.integer_range is not None:
        low, high = spec.integer_range
        out.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
    return out


def _is_real(default: Any) -> bool:
    """Whether a spec's default is real: a float or a list of floats.

    Such a parameter also takes integers (``-p gain:=0``, ``gyro_bias:=[0, 0, 0]``), which rclpy
    would refuse as another type before the spec's parser could turn them into floats; any other
    type gets the parser's reason.
    """
    if isinstance(default, list):
        return bool(default) and all(isinstance(v, float) for v in default)
    return isinstance(default, float)


class ParameterSet:
    """Declares ``specs`` on ``node`` and keeps their parsed values.

    The parsed values are in :attr:`values`, the raw ones, as set, in :attr:`raw`. As
    rclpy's own demo (demo_nodes_py ``set_parameters_callback``) has it, a set is validated
    in the on-set callback and applied in the post-set one, after rclpy has stored it.
    ``on_change`` (and every callback of :meth:`add_on_change`, in that order) is called with
    the names that changed after a successful update, so the node can rebuild what depends on
    them; it must not fail. ``check`` (e.g.
    :func:`~msm_ros.controller.parameters.check_controller`) sees all values of each set
    and refuses it with its ConfigError's reason; at start-up its ConfigError is raised.
    """

    def __init__(self, node: Node, specs: Iterable[Spec],
                 on_change: Callable[[set[str]], None] | None = None, *,
                 check: Callable[[Mapping[str, Any]], None] | None = None,
                 reconfigurable: Callable[[], bool] | None = None) -> None:
        self._specs = {spec.name: spec for spec in specs}
        self._on_change = [] if on_change is None else [on_change]
        self._check = check
        #: a managed node's read-only specs are settable while this says so (unconfigured)
        self._reconfigurable = reconfigurable
        self.values: dict[str, Any] = {}
        self.raw: dict[str, Any] = {}
        self._declared = False
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)
        for spec in self._specs.values():
            default = (Parameter.Type[spec.default.name]
                       if isinstance(spec.default, EmptyArray) else spec.default)
            if reconfigurable is not None and spec.read_only:
                spec = replace(spec, read_only=False,
                               description=spec.description + ' (applied on configure)')
            node.declare_parameter(spec.name, default, descriptor(spec))
        self._declared = True
        if check is not None and reconfigurable is None:  # managed: checked on configure
            check(self.values)

    def check_all(self) -> None:
        """Run ``check`` on the values now (a managed node's configure).

        Raises:
            ConfigError: the values disagree, with the reason.
        """
        if self._check is not None:
            self._check(self.values)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def add_on_change(self, callback: Callable[[set[str]], None]) -> None:
        """Call ``callback`` with the changed names after each update, after those before."""
        self._on_change.append(callback)

    def _parsed(self, parameters: Sequence[Parameter]) -> dict[str, Any]:
        """The parsed values of the parameters that are ours (others are left alone).

        Raises:
            ValueError: a value its spec refuses, the reason prefixed with the name.
        """
        parsed = {}
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is not None:
                try:
                    parsed[parameter.name] = spec.check(parameter.value)
                except (TypeError, ValueError) as err:
                    raise ValueError(f'{parameter.name}: {err}') from err
        return parsed

    def _validate(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        """The on-set callback: refuse a set a spec or ``check`` refuses, change nothing."""
        try:
            parsed = self._parsed(parameters)
            frozen = [name for name in parsed if self._specs[name].read_only]
            if frozen and self._declared and self._reconfigurable is not None \
                    and not self._reconfigurable():
                raise ValueError(f'{", ".join(frozen)}: applied on configure; set while '
                                 'the node is unconfigured (cleanup first)')
            unconfigured = self._reconfigurable is not None and self._reconfigurable()
            if self._declared and self._check is not None and not unconfigured:
                self._check({**self.values, **parsed})
        except (ValueError, ConfigError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply(self, parameters: Sequence[Parameter]) -> None:
        """The post-set callback: keep the values rclpy has set, tell ``on_change``."""
        parsed = self._parsed(parameters)  # validated: the parsers take them again
        self.values.update(parsed)
        self.raw.update((p.name, p.value) for p in parameters if p.name in parsed)
        if parsed and self._declared:
            for callback in self._on_change:
                callback(set(parsed))


class ParameterRecords:
    """The node's ``~/parameters`` topic (std_msgs/String).

    Its parameters as JSON records (:func:`~msm_ros.servo.spec.parameters_json`), for
    ``msm_logger`` and replay.
    """

    def __init__(self, node: Node, params: ParameterSet) -> None:
        self._node, self._params = node, params
        self._record, self._subscribers = String(), 0
        self.publisher = node.create_publisher(String, '~/parameters', PARAMETERS_QOS)

    def publish(self, changed: set[str], *, after_stamp_ns: int | None) -> None:
        """A record of the values now, naming ``changed``, in force after ``after_stamp_ns``.

        A reader matched since the last :meth:`announce` gets the record in force until now
        first: a bag then never starts with a change whose prior values it lacks.
        """
        self.announce()
        self._record = String(data=parameters_json(
            self._params.raw, changed, node=self._node.get_fully_qualified_name(),
            after_stamp_ns=after_stamp_ns))
        self.publisher.publish(self._record)

    def announce(self) -> None:
        """A new subscriber (the logger) gets the latest record.

        The others get it twice, which :func:`~msm_ros.analysis.replay.recorded_parameters` drops.
        """
        subscribers = self.publisher.get_subscription_count()
        if subscribers > self._subscribers:
            self.publisher.publish(self._record)
        self._subscribers = subscribers
