"""Declared, described and validated node parameters.

Each :class:`Spec` declares one parameter with a :class:`ParameterDescriptor` and a parser
that turns the raw value into what the node uses or raises ValueError with the reason.
The same parser guards the initial value (params file, ``-p``) and every later change, so
a bad value fails at start-up or comes back in ``SetParametersResult.reason``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Sequence

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ['Spec', 'ParameterSet', 'finite', 'positive', 'non_negative', 'one_of', 'vector3',
           'number_range']


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, description (with units) and a parser."""

    name: str
    default: Any
    description: str
    parse: Callable[[Any], Any] = lambda value: value
    read_only: bool = False
    constraints: str = ''
    floating_point_range: tuple[float, float] | None = None

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(
            name=self.name, description=self.description, read_only=self.read_only,
            additional_constraints=self.constraints)
        if self.floating_point_range is not None:
            low, high = self.floating_point_range
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=low, to_value=high, step=0.0)]
        return descriptor


class ParameterSet:
    """Declares ``specs`` on ``node`` and keeps their parsed values in :attr:`values`.

    ``on_change`` is called with the names that changed after a successful update, so the
    node can rebuild what depends on them; it must not fail.
    """

    def __init__(self, node: Node, specs: Iterable[Spec],
                 on_change: Callable[[set[str]], None] | None = None) -> None:
        self._specs = {spec.name: spec for spec in specs}
        self._on_change = on_change
        self.values: dict[str, Any] = {}
        self._declared = False
        node.add_on_set_parameters_callback(self._validate)
        for spec in self._specs.values():
            node.declare_parameter(spec.name, spec.default, spec.descriptor())
        self._declared = True

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def _validate(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        parsed = {}
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            try:
                parsed[parameter.name] = spec.parse(parameter.value)
            except (TypeError, ValueError) as err:
                return SetParametersResult(successful=False, reason=f'{parameter.name}: {err}')
        self.values.update(parsed)
        if parsed and self._declared and self._on_change is not None:
            self._on_change(set(parsed))
        return SetParametersResult(successful=True)


def finite(value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'must be finite, got {value}')
    return value


def positive(value: float) -> float:
    value = finite(value)
    if value <= 0.0:
        raise ValueError(f'must be > 0, got {value}')
    return value


def non_negative(value: float) -> float:
    value = finite(value)
    if value < 0.0:
        raise ValueError(f'must be >= 0, got {value}')
    return value


def number_range(low: float, high: float) -> Callable[[float], float]:
    def parse(value: float) -> float:
        value = finite(value)
        if not low <= value <= high:
            raise ValueError(f'must be in [{low}, {high}], got {value}')
        return value
    return parse


def one_of(*choices: str) -> Callable[[str], str]:
    def parse(value: str) -> str:
        if value not in choices:
            raise ValueError(f'must be one of {", ".join(choices)}, got {value!r}')
        return value
    return parse


def vector3(value: Sequence[float]) -> list[float]:
    values = [finite(v) for v in value]
    if len(values) != 3:
        raise ValueError(f'needs 3 numbers, got {len(values)}')
    return values
