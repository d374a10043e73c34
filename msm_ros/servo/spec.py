# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes' parameter machinery (pure, no rclpy): :class:`Spec`, validators, a parser.

Each :class:`Spec` is one parameter: name, default, description (with units), a parser that
turns the raw value into what the core uses (or raises ValueError with the reason), and the
range ``ros2 param describe`` shows, which :meth:`Spec.check` enforces. Each node's
``parameters`` module lists its specs (the docs' parameter tables are generated from them);
:func:`parse_parameters` applies defaults and overrides as the nodes do at start-up, so the
replay of a recording builds the controller exactly as the node did.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from msm_ros.errors import ConfigError
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.authority import parse_source
from msm_ros.servo.sensor import Mounting

__all__ = ['Spec', 'EmptyArray', 'STRING_ARRAY', 'INT_MAX', 'parse_parameters',
           'parameters_json', 'parameters_from_json',
           # validators (a declared range is enforced by Spec.check, not by these)
           'finite', 'positive', 'limit', 'integer', 'one_of', 'Choice', 'vector3', 'numbers',
           'names', 'bounds', 'booleans', 'topics', 'RELIABILITY', 'QOS_DEPTH',
           # specs shared by several nodes
           'inertia_spec', 'sensor_to_body_spec', 'command_source_spec', 'actuator_set_specs',
           'visualization_specs']


@dataclass(frozen=True)
class EmptyArray:
    """The default of an array parameter that starts empty.

    rclpy declares it by type, ``Parameter.Type.<name>`` (:mod:`msm_ros.nodes.parameters`
    maps it).
    """

    name: str


#: Default of a string-array parameter with no values.
STRING_ARRAY = EmptyArray('STRING_ARRAY')
INT_MAX = 2 ** 63 - 1


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, description (with units), parser and range.

    ``floating_point_range``/``integer_range`` (inclusive bounds) are shown in the
    parameter descriptor and enforced by :meth:`check`; the parser converts the type and
    enforces what such a range cannot say (finite, an open bound, a choice). ``constraints``
    says it in words; a :func:`one_of` parser fills it with its choices.
    """

    name: str
    default: Any
    description: str
    parse: Callable[[Any], Any] = lambda value: value
    read_only: bool = False
    constraints: str = ''
    floating_point_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if not self.constraints and isinstance(self.parse, Choice):
            object.__setattr__(self, 'constraints', ' | '.join(self.parse.choices))

    def check(self, raw: Any) -> Any:
        """``raw`` parsed, and within the declared range (as rclpy checks it on a node).

        Raises:
            ValueError: with the reason (TypeError for a value of the wrong type).
        """
        value = self.parse(raw)
        bounds = self.integer_range or self.floating_point_range
        if bounds is not None and not bounds[0] <= value <= bounds[1]:
            low, high = bounds
            raise ValueError(f'must be >= {low}, got {value}' if high in (math.inf, INT_MAX)
                             else f'must be in [{low}, {high}], got {value}')
        return value


# -- validators: each returns the parsed value or raises ValueError naming it ---------------
def _number(value: float) -> float:
    """Return ``value`` as a float; a bool is refused (Python takes it for 1, a parameter not)."""
    if isinstance(value, bool):
        raise ValueError(f'must be a number, got {value}')
    return float(value)


def finite(value: float) -> float:
    """A finite number (the parser of a float whose range Spec declares)."""
    value = _number(value)
    if not math.isfinite(value):
        raise ValueError(f'must be finite, got {value}')
    return value


def positive(value: float) -> float:
    """A finite number > 0 (an open bound, which a declared range cannot say)."""
    value = finite(value)
    if value <= 0.0:
        raise ValueError(f'must be > 0, got {value}')
    return value


def limit(value: float) -> float:
    """A limit: a number, inf allowed (0 or inf switches it off), NaN refused."""
    value = _number(value)
    if math.isnan(value):
        raise ValueError(f'must be a number (0 or inf = off), got {value}')
    return value


def integer(value: int) -> int:
    """An integer (the parser of an integer whose range Spec declares)."""
    return int(value)


@dataclass(frozen=True)
class Choice:
    """A parser that accepts one of ``choices`` (the parameter's constraints)."""

    choices: tuple[str, ...]

    def __call__(self, value: str) -> str:
        """``value`` if it is one of the choices; else ValueError naming them."""
        if value not in self.choices:
            raise ValueError(f'must be one of {", ".join(self.choices)}, got {value!r}')
        return value


def one_of(*choices: str) -> Choice:
    """A parser that accepts one of ``choices``."""
    return Choice(choices)


def vector3(value: Sequence[float]) -> list[float]:
    """Three finite numbers."""
    values = [finite(v) for v in value]
    if len(values) != 3:
        raise ValueError(f'needs 3 numbers, got {len(values)}')
    return values


def numbers(value: Sequence[float]) -> list[float]:
    """A non-empty list of finite numbers."""
    values = [finite(v) for v in value]
    if not values:
        raise ValueError('needs at least one number, got none')
    return values


def topics(value: Sequence[str] | None) -> list[str]:
    """Topic names, none empty (None: no topics)."""
    names = list(value or [])
    if any(not name for name in names):
        raise ValueError('topic names must not be empty')
    return names


# -- the nodes' parameters ---------------------------------------------------------------
RELIABILITY = one_of('best_effort', 'reliable')
QOS_DEPTH = (1, 1000)


def inertia_spec(frame: str, *, read_only: bool = False) -> Spec:
    """``inertia``, σ given in ``frame``."""
    return Spec('inertia', [10.0, 5.0, 1.0],
                'Inertia tensor σ, kg·m²: 3 principal moments or 9 entries (row-major, '
                f'symmetric positive definite) in the {frame}', InertiaTensor.from_values,
                read_only=read_only)


def sensor_to_body_spec(what: str) -> Spec:
    """``sensor_to_body``, the mounting of the ``what`` frame."""
    return Spec('sensor_to_body', [0.0, 0.0, 0.0, 1.0], f'Rotation R of the {what} frame '
                'into the body frame, ω_body = R ω_sensor: quaternion x, y, z, w',
                Mounting.from_quaternion, read_only=True)


#: ``managed`` of the nodes that command actuators (msm_controller, msm_allocator).
MANAGED = Spec('managed', False, 'Start as a managed (lifecycle) node: unconfigured, driven by '
               '~/change_state (configure, activate, deactivate, cleanup, shutdown); the '
               'read-only parameters become settable while unconfigured and apply on '
               'configure. false: configured and active at start-up, as an unmanaged node',
               bool, read_only=True)


def command_source_spec(topics: str) -> Spec:
    """``command_source`` of a node that acts on ``topics`` (:mod:`msm_ros.servo.authority`)."""
    return Spec('command_source', '', f'The one node whose {topics} is used: /namespace/name, '
                'or name (any namespace); empty = the first publisher seen. A second '
                'publisher, or only another one, blocks (zero torque, /diagnostics ERROR '
                'naming every publishing node) until it is gone', parse_source)


def visualization_specs(state: str) -> list[Spec]:
    """``visualization`` and its period: ``pose`` and ``markers`` of ``state`` for the eye.

    Off by default: it costs the loop (docs/visualization.md, measured).
    """
    return [
        Spec('visualization', False, f'Publish pose (geometry_msgs/PoseStamped) and markers '
             f'(visualization_msgs/MarkerArray: body, L, ω, τ, target axis) of {state}, '
             'frame world (docs/visualization.md)', bool, read_only=True),
        Spec('visualization_period', 0.5, 'visualization: sim seconds between two scenes '
             '(stamp time; never more often than the samples)', finite, read_only=True,
             floating_point_range=(0.0, 3600.0)),
        Spec('visualization_max_rate', 30.0, 'visualization: at most this many scenes per '
             'wall second (steady clock), for the eye: a fast lockstep run is not slowed; 0 = '
             'no cap (every visualization_period of sim time)', finite, read_only=True,
             floating_point_range=(0.0, 1e4)),
    ]


def parse_parameters(specs: Iterable[Spec], overrides: Mapping[str, Any] | None = None, *,
                     check: Callable[[Mapping[str, Any]], None] | None = None
                     ) -> dict[str, Any]:
    """Parse the defaults of ``specs`` with ``overrides``, then run ``check`` on all of them.

    ``overrides`` are raw values, as in a params file; ``check`` is e.g.
    :func:`~msm_ros.controller.parameters.check_controller`.

    Raises:
        ConfigError: an override names no parameter of ``specs``, or a value its parser
            (or ``check``) refuses; the message names the parameter and the reason.
    """
    by_name = {spec.name: spec for spec in specs}
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(by_name))
    if unknown:
        raise ConfigError(f'unknown parameter {", ".join(unknown)}; known: '
                          + ', '.join(by_name))
    values = {}
    for name, spec in by_name.items():
        raw = overrides.get(name, spec.default)
        if isinstance(raw, EmptyArray):
            raw = []
        try:
            values[name] = spec.check(raw)
        except (TypeError, ValueError) as err:
            raise ConfigError(f'{name}: {err}') from err
    if check is not None:
        check(values)
    return values


def _plain(value: Any) -> Any:
    """A raw parameter value as JSON can hold it (rclpy hands arrays as array.array)."""
    return value if isinstance(value, (str, bool, int, float)) or value is None \
        else [_plain(v) for v in value]


def parameters_json(raw: Mapping[str, Any], changed: Iterable[str], *, node: str,
                    after_stamp_ns: int | None = None) -> str:
    """Return the JSON record of a node's parameters (what ``~/parameters`` carries).

    The record holds every raw value, the names just set and the stamp (ns) of the last
    sample accepted before they took effect (None: before any); inf/NaN as JSON's
    Infinity/NaN.
    """
    return json.dumps({'node': node, 'parameters': {k: _plain(v) for k, v in raw.items()},
                       'changed': sorted(changed), 'after_stamp_ns': after_stamp_ns})


def parameters_from_json(text: str) -> tuple[dict[str, Any], set[str], int | None]:
    """Return the raw values, the changed names and ``after_stamp_ns`` of a record.

    ``text`` is a :func:`parameters_json` record.

    Raises:
        ConfigError: ``text`` is not such a record.
    """
    try:
        record = json.loads(text)
        after = record.get('after_stamp_ns')
        return (dict(record['parameters']), set(record['changed']),
                None if after is None else int(after))
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ConfigError(f'not a parameters record ({err}): {text[:80]!r}') from err


def names(value: Sequence[str]) -> list[str]:
    """One or more distinct, non-empty names."""
    names = [str(name) for name in value]
    if not names or any(not name for name in names) or len(set(names)) != len(names):
        raise ValueError(f'needs one or more distinct, non-empty names, got {names}')
    return names


def bounds(value: Sequence[float]) -> list[float]:
    """One or more finite numbers, all > 0."""
    bounds = numbers(value)
    if any(b <= 0.0 for b in bounds):
        raise ValueError(f'must all be > 0, got {bounds}')
    return bounds


def booleans(value: Sequence[bool]) -> list[bool]:
    """Booleans (None: none)."""
    flags = list(value or [])
    if not all(isinstance(flag, bool) for flag in flags):
        raise ValueError(f'must be booleans, got {flags}')
    return flags


def actuator_set_specs(whose: str, saturation: str = 'each one clips on its own') -> list[Spec]:
    """``joints``, ``actuator_axes`` and ``actuator_limits`` of an actuator set."""
    return [
        Spec('joints', ['motor_x', 'motor_y', 'motor_z'], whose + 'Actuator (joint) names, '
             'N of them: the order of commands and of joint_commands', names, read_only=True),
        Spec('actuator_axes', [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
             whose + 'Body-frame torque per unit command of each actuator, N·m: the 3 × N '
             'matrix A row major (x row, y row, z row; column i = actuator i)', numbers,
             read_only=True),
        Spec('actuator_limits', [1.0, 1.0, 1.0], whose + 'Bound on |command| of each '
             f'actuator (N values, or one for all), in command units; {saturation}', bounds,
             read_only=True),
    ]


