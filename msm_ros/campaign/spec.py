# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The campaign SPEC (YAML): grids and distributions over the :class:`~.schema.Case` fields.

:func:`expand` turns a SPEC (keys ``description``, ``seed``, ``samples``, ``repeats``, ``base``,
``grid``, ``random``; a vector field whole or as ``NAME_1..3``) into cases, deterministically:
grid points (row-major, SPEC order) × samples × repeats, every seed derived from the SPEC's
through numpy's SeedSequence. Every row is checked by the validators of the node parameters it
stands for before any run; a bad SPEC raises one :class:`~msm_ros.errors.ConfigError` naming the
key. The long form: docs/campaigns.md (The SPEC).
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from msm_ros.campaign.scalar import PARAMETERS, controller_overrides, simulator_overrides
from msm_ros.campaign.schema import ACTUATIONS, CASE_FIELDS, Case
from msm_ros.controller.parameters import check_controller, controller_specs
from msm_ros.errors import ConfigError
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.spec import Spec, parse_parameters
from msm_ros.simulator.parameters import simulator_specs

__all__ = ['Campaign', 'load_spec', 'expand', 'field_value', 'spec_digest', 'TOP_KEYS',
           'UNPHYSICAL',
           'FIELD_KEYS', 'VECTOR_FIELDS', 'DISTRIBUTIONS', 'RANGES']

TOP_KEYS = ('description', 'seed', 'samples', 'repeats', 'unphysical_inertia', 'base', 'grid',
            'random')
#: What ``unphysical_inertia`` does with rows whose σ breaks I_max ≤ I_mid + I_min.
UNPHYSICAL = ('flag', 'refuse')
DISTRIBUTIONS = {'uniform': ('low', 'high'), 'normal': ('mean', 'std'),
                 'lognormal': ('mean', 'sigma')}
RANGES = ('linspace', 'logspace')
_DEFAULTS = Case()
VECTOR_FIELDS = ('inertia', 'model_inertia', 'initial_angular_momentum', 'gyro_bias',
                 'mounting_error', 'residual_dipole', 'disturbance_torque')
_FLOATS = ('gain', 'control_period', 'duration', 'dt', 'gyro_noise_std', 'latency',
           'torque_limit', 'dipole_limit', 'disturbance_torque_std')
#: Fields of a few named values: the choices.
_CHOICES = {'actuation': ACTUATIONS, 'orbit': ('circular', 'tle'),
            'field_model': ('dipole', 'igrf')}
_COMPONENTS = {f'{name}_{i + 1}': (name, i) for name in VECTOR_FIELDS for i in range(3)}
#: Every key base, grid and random accept: the Case fields and the vector components.
FIELD_KEYS = (*CASE_FIELDS, *_COMPONENTS)


@dataclass(frozen=True)
class Campaign:
    """An expanded SPEC: the cases in row order and how they were made.

    ``axes``: grid key → its values (in order); ``sampled``: the keys of ``random``;
    ``sources``: Case field → the SPEC key that set it (``base.dt``, ``grid.gain``, ...);
    ``digest``: :func:`spec_digest` of the SPEC.
    """

    spec: Mapping[str, Any]
    cases: tuple[Case, ...]
    axes: dict[str, list[Any]]
    sampled: tuple[str, ...]
    sources: dict[str, str]
    digest: str
    #: rows whose true or model inertia no rigid body has (InertiaTensor.physical_problem)
    unphysical_rows: tuple[int, ...] = ()


class _Loader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML ships no types
    """YAML 1.1 safe loading, with 1e-3 (no dot) read as a float as YAML 1.2 does."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'''^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$''', re.X),
    list('-+0123456789.'))


def load_spec(path: str | Path) -> Campaign:
    """Read and :func:`expand` the SPEC file ``path``.

    Raises:
        ConfigError: an unreadable file, invalid YAML or a bad SPEC (named key).
    """
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise ConfigError(f'SPEC {path}: cannot read it ({err.strerror})') from err
    try:
        spec = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as err:
        raise ConfigError(f'SPEC {path}: not valid YAML ({err})'.replace('\n', ' ')) from err
    return expand(spec)


def spec_digest(spec: Mapping[str, Any]) -> str:
    """SHA-256 of the SPEC's content (key order, comments and layout do not count)."""
    text = json.dumps(spec, sort_keys=True, separators=(',', ':'), default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _unknown(key: object, known: Sequence[str], where: str) -> ConfigError:
    close = difflib.get_close_matches(str(key), known, n=1)
    hint = f'; did you mean {close[0]!r}?' if close else f'; known: {", ".join(known)}'
    return ConfigError(f'{where}: unknown key {key!r}{hint}')


def _integer(spec: Mapping[str, Any], key: str, default: int, low: int) -> int:
    value = spec.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f'{key}: must be an integer, got {value!r}')
    if value < low:
        raise ConfigError(f'{key}: must be >= {low}, got {value}')
    return value


def _section(spec: Mapping[str, Any], name: str) -> dict[str, Any]:
    section = spec.get(name) or {}
    if not isinstance(section, Mapping):
        raise ConfigError(f'{name}: must be a mapping of field: value, got {section!r}')
    for key in section:
        if key not in FIELD_KEYS:
            raise _unknown(key, FIELD_KEYS, name)
    return dict(section)


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _kind(key: str) -> str:
    if key in _COMPONENTS or key in _FLOATS:
        return 'number'
    if key in VECTOR_FIELDS:
        return 'vector'
    if key in _CHOICES:
        return 'choice'
    return {'energy_conserving_hold': 'bool', 'gravity_gradient': 'bool', 'seed': 'integer',
            'tle': 'lines', 'epoch': 'text'}[key]


def _typed(key: str, value: Any, where: str) -> Any:
    """``value`` for ``key`` as a Case holds it, or ConfigError naming ``where``."""
    kind = _kind(key)
    if kind == 'number' and _is_number(value):
        return float(value)
    if kind == 'vector':
        if value is None and key == 'model_inertia':
            return None
        if isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 3 \
                and all(_is_number(v) for v in value):
            return tuple(float(v) for v in value)
        raise ConfigError(f'{where}: must be a list of 3 numbers'
                          f'{" or null" if key == "model_inertia" else ""}, got {value!r}')
    if kind == 'bool' and isinstance(value, bool):
        return value
    if kind == 'integer' and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == 'choice':
        if value in _CHOICES[key]:
            return value
        raise ConfigError(f'{where}: must be one of {", ".join(_CHOICES[key])}, got {value!r}')
    if kind == 'text' and isinstance(value, str):
        return value
    if kind == 'lines' and isinstance(value, Sequence) and not isinstance(value, str) \
            and all(isinstance(line, str) for line in value):
        return tuple(value)
    wanted = {'number': 'a number', 'bool': 'true or false', 'integer': 'an integer',
              'text': 'a string', 'lines': 'a list of strings (the two TLE lines)'}[kind]
    raise ConfigError(f'{where}: must be {wanted}, got {value!r} ({type(value).__name__})')


def _range(key: str, value: Mapping[str, Any], where: str) -> list[Any]:
    if len(value) != 1 or next(iter(value)) not in RANGES:
        raise ConfigError(f'{where}: a grid axis is a list of values or one of '
                          f'{{{", ".join(RANGES)}: [start, stop, num]}}, got {value!r}')
    kind, args = next(iter(value.items()))
    where = f'{where}.{kind}'
    if _kind(key) not in ('number', 'vector'):
        raise ConfigError(f'{where}: {key} is not numeric; list its values')
    if not (isinstance(args, Sequence) and len(args) == 3):
        raise ConfigError(f'{where}: needs [start, stop, num], got {args!r}')
    start, stop, num = args
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise ConfigError(f'{where}: an empty range (num must be an integer >= 1, '
                          f'got {num!r})')
    ends = [_typed(key, end, where) for end in (start, stop)]
    if any(end is None for end in ends):
        raise ConfigError(f'{where}: needs numeric endpoints, got {args!r}')
    if kind == 'logspace' and np.any(np.asarray(ends) <= 0.0):
        raise ConfigError(f'{where}: logspace needs endpoints > 0, got {start!r}, {stop!r}')
    low, high = np.asarray(ends[0], dtype=float), np.asarray(ends[1], dtype=float)
    points = (np.geomspace(low, high, num) if kind == 'logspace'
              else np.linspace(low, high, num))
    return [_typed(key, point.tolist(), where) for point in points]


def _axis(key: str, value: Any) -> list[Any]:
    where = f'grid.{key}'
    if isinstance(value, Mapping):
        return _range(key, value, where)
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise ConfigError(f'{where}: a grid axis is a list of values or a '
                          f'{" / ".join(RANGES)} range, got {value!r}')
    if not value:
        raise ConfigError(f'{where}: an empty list of values')
    return [_typed(key, v, f'{where}[{i}]') for i, v in enumerate(value)]


@dataclass(frozen=True)
class _Distribution:
    key: str
    kind: str
    parameters: tuple[Any, Any]
    seed: np.random.SeedSequence

    def draw(self, count: int) -> list[Any]:
        rng = np.random.default_rng(self.seed)
        shape = (count, 3) if self.key in VECTOR_FIELDS else (count,)
        a, b = (np.broadcast_to(np.asarray(p, dtype=float), shape) for p in self.parameters)
        if self.kind == 'uniform':
            values = rng.uniform(a, b, shape)
        elif self.kind == 'normal':
            values = rng.normal(a, b, shape)
        else:
            values = rng.lognormal(a, b, shape)
        return [tuple(v) if self.key in VECTOR_FIELDS else float(v) for v in values.tolist()]


def _distribution(key: str, value: Any, index: int, spec_seed: int) -> _Distribution:
    where = f'random.{key}'
    if _kind(key) not in ('number', 'vector'):
        raise ConfigError(f'{where}: {key} is not numeric; list its values in grid')
    if not isinstance(value, Mapping):
        raise ConfigError(f'{where}: needs one of {", ".join(DISTRIBUTIONS)}, got {value!r}')
    kinds = [k for k in value if k != 'seed']
    for k in kinds:
        if k not in DISTRIBUTIONS:
            raise _unknown(k, (*DISTRIBUTIONS, 'seed'), where)
    if len(kinds) != 1:
        raise ConfigError(f'{where}: needs exactly one of {", ".join(DISTRIBUTIONS)}, got '
                          f'{kinds or "none"}')
    kind = kinds[0]
    names = DISTRIBUTIONS[kind]
    where = f'{where}.{kind}'
    raw = value[kind]
    if isinstance(raw, Mapping):
        for name in raw:
            if name not in names:
                raise _unknown(name, names, where)
        missing = [name for name in names if name not in raw]
        if missing:
            raise ConfigError(f'{where}: needs {", ".join(missing)}')
        raw = [raw[name] for name in names]
    if not isinstance(raw, Sequence) or isinstance(raw, str) or len(raw) != 2:
        raise ConfigError(f'{where}: needs [{", ".join(names)}], got {raw!r}')
    parameters = []
    for name, p in zip(names, raw, strict=True):
        ok = _is_number(p) or (key in VECTOR_FIELDS and isinstance(p, Sequence)
                               and len(p) == 3 and all(_is_number(v) for v in p))
        if not ok:
            raise ConfigError(f'{where}.{name}: must be a number'
                              f'{" or 3 numbers" if key in VECTOR_FIELDS else ""}, got {p!r}')
        parameters.append(np.asarray(p, dtype=float))
    first, second = parameters
    if not (np.all(np.isfinite(first)) and np.all(np.isfinite(second))):
        raise ConfigError(f'{where}: parameters must be finite, got {raw!r}')
    if kind == 'uniform' and np.any(second < first):
        raise ConfigError(f'{where}: an empty range (high < low): {raw!r}')
    if kind != 'uniform' and np.any(second < 0.0):
        raise ConfigError(f'{where}.{names[1]}: must be >= 0, got {raw[1]!r}')
    own = value.get('seed')
    if own is not None and (isinstance(own, bool) or not isinstance(own, int) or own < 0):
        raise ConfigError(f'{where.rsplit(".", 1)[0]}.seed: must be an integer >= 0, '
                          f'got {own!r}')
    seed = (np.random.SeedSequence(own) if own is not None
            else np.random.SeedSequence(spec_seed, spawn_key=(1, index)))
    return _Distribution(key, kind, (first.tolist(), second.tolist()), seed)


def field_value(case: Case, key: str) -> Any:
    """The value of SPEC key ``key`` (a field or a component ``NAME_i``) in ``case``."""
    if key in _COMPONENTS:
        name, i = _COMPONENTS[key]
        vector = getattr(case, name)
        if vector is None:  # model_inertia None: the true inertia
            vector = case.inertia
        return vector[i]
    return getattr(case, key)


def _apply(values: dict[str, Any], settings: Mapping[str, Any]) -> None:
    """Set whole fields, then components onto the row's vectors.

    (those of model_inertia last: they start from the row's final inertia).
    """
    for key, value in settings.items():
        if key not in _COMPONENTS:
            values[key] = value
    components = sorted((key for key in settings if key in _COMPONENTS),
                        key=lambda key: _COMPONENTS[key][0] == 'model_inertia')
    for key in components:
        name, i = _COMPONENTS[key]
        vector = values.get(name)
        if vector is None:  # model_inertia None: the true inertia
            vector = values['inertia']
        vector = list(vector)
        vector[i] = settings[key]
        values[name] = tuple(vector)


def _check_overlaps(sections: dict[str, dict[str, Any]]) -> None:
    seen: dict[str, str] = {}
    for section, settings in sections.items():
        for key in settings:
            if key in seen:
                raise ConfigError(f'{section}.{key}: also set in {seen[key]}.{key}; set it in '
                                  'one place')
            seen[key] = section
    for section in ('grid', 'random'):
        for key in sections[section]:
            name = _COMPONENTS.get(key, (key, 0))[0]
            if key in _COMPONENTS and name in seen and seen[name] != 'base':
                raise ConfigError(f'{section}.{key}: {name} is varied whole in '
                                  f'{seen[name]}.{name}; vary it whole or per component')


def _sources(sections: dict[str, dict[str, Any]]) -> dict[str, str]:
    sources = dict.fromkeys(CASE_FIELDS, 'the Case default')
    for section, settings in sections.items():
        for key in settings:
            sources[_COMPONENTS.get(key, (key, 0))[0]] = f'{section}.{key}'
    return sources


def _parameter_specs() -> dict[str, dict[str, Spec]]:
    return {'simulator': {spec.name: spec for spec in simulator_specs()},
            'controller': {spec.name: spec for spec in controller_specs()}}


def _validate(case: Case, row: int, sources: Mapping[str, str],
              specs: Mapping[str, Mapping[str, Spec]], checked: set[Any]) -> None:
    """The nodes' validators on ``case`` (row ``row``); one error naming the SPEC key.

    ``checked`` holds the (field, value) pairs and controller settings already found good
    (rows share most values: each is checked once).
    """
    raw = {'simulator': simulator_overrides(case), 'controller': controller_overrides(case)}
    where = f' (row {row})'

    def fail(name: str, reason: str) -> ConfigError:
        return ConfigError(f'{sources[name]}{where}: {name} = {field_value(case, name)!r}: '
                           f'{reason}')

    if case.duration <= 0.0:
        raise fail('duration', 'must be > 0 s (a campaign run ends)')
    for name, targets in PARAMETERS.items():
        key = (name, getattr(case, name))
        if key in checked:
            continue
        for node, parameter in targets:
            try:
                specs[node][parameter].check(raw[node][parameter])
            except (TypeError, ValueError) as err:
                raise fail(name, f'{err} ({node} parameter {parameter})') from err
        checked.add(key)
    controller = tuple(sorted((k, repr(v)) for k, v in raw['controller'].items()))
    if controller in checked:
        return
    try:  # what spans several parameters (the Casimir's bound on |τ|)
        parse_parameters(specs['controller'].values(), raw['controller'], check=check_controller)
    except ConfigError as err:
        raise fail('gain', str(err)) from err
    checked.add(controller)


def expand(spec: Any) -> Campaign:
    """The cases of ``spec`` (a parsed SPEC mapping), validated (module docstring).

    Raises:
        ConfigError: the first problem, naming the SPEC key.
    """
    if not isinstance(spec, Mapping):
        raise ConfigError(f'SPEC: must be a mapping with keys {", ".join(TOP_KEYS)}, got '
                          f'{type(spec).__name__}')
    for key in spec:
        if key not in TOP_KEYS:
            raise _unknown(key, TOP_KEYS, 'SPEC')
    seed = _integer(spec, 'seed', 0, 0)
    samples = _integer(spec, 'samples', 1, 1)
    repeats = _integer(spec, 'repeats', 1, 1)
    sections = {name: _section(spec, name) for name in ('base', 'grid', 'random')}
    _check_overlaps(sections)
    base = {key: _typed(key, value, f'base.{key}') for key, value in sections['base'].items()}
    axes = {key: _axis(key, value) for key, value in sections['grid'].items()}
    distributions = [_distribution(key, value, k, seed)
                     for k, (key, value) in enumerate(sections['random'].items())]
    draws = {d.key: d.draw(samples) for d in distributions}
    explicit_seed = 'seed' in base or 'seed' in axes
    if explicit_seed and repeats > 1:
        raise ConfigError(f'repeats: {repeats} repeats need their own seeds; do not set seed '
                          'in base or grid (row seeds derive from the SPEC seed)')
    sources = _sources(sections)
    specs = _parameter_specs()
    defaults = {f.name: getattr(_DEFAULTS, f.name) for f in fields(Case)}
    cases: list[Case] = []
    checked: set[Any] = set()
    for point in itertools.product(*axes.values()):
        for sample in range(samples):
            values = dict(defaults)
            _apply(values, {**base, **dict(zip(axes, point, strict=True)),
                            **{key: draws[key][sample] for key in draws}})
            for _ in range(repeats):
                row = len(cases)
                case = Case(**values)
                if not explicit_seed:
                    state = np.random.SeedSequence(seed, spawn_key=(0, row)).generate_state(1)
                    case = replace(case, seed=int(state[0]))
                _validate(case, row, sources, specs, checked)
                cases.append(case)
    unphysical = _unphysical_rows(cases, spec.get('unphysical_inertia', 'flag'))
    return Campaign(spec, tuple(cases), axes, tuple(draws), sources, spec_digest(spec),
                    unphysical)


def _unphysical_rows(cases: Sequence[Case], policy: object) -> tuple[int, ...]:
    """The rows whose true or model σ no rigid body has; with ``refuse``, an error instead.

    Raises:
        ConfigError: ``policy`` is not one of :data:`UNPHYSICAL`, or it is ``refuse`` and a
            row's inertia breaks the triangle inequality (the message names the first).
    """
    if policy not in UNPHYSICAL:
        raise ConfigError(f'unphysical_inertia: must be one of {", ".join(UNPHYSICAL)}, got '
                          f'{policy!r}')
    rows, problems = [], {}
    for row, case in enumerate(cases):
        for name in ('inertia', 'model_inertia'):
            moments = getattr(case, name)
            if moments is None:
                continue
            key = tuple(moments)
            if key not in problems:
                problems[key] = InertiaTensor.from_values(key).physical_problem
            if problems[key] is not None:
                if policy == 'refuse':
                    raise ConfigError(f'unphysical_inertia: refuse: row {row}: {name} '
                                      f'{list(key)}: {problems[key]}')
                rows.append(row)
                break
    return tuple(rows)

