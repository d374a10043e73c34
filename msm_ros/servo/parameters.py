# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of the three nodes (pure, no rclpy): specs, validators and a parser.

Each :class:`Spec` is one parameter: name, default, description (with units), a parser that
turns the raw value into what the core uses or raises ValueError with the reason, and the
range shown by ``ros2 param describe``. :func:`controller_specs`, :func:`simulator_specs`
and :func:`logger_specs` list the nodes' parameters (the docs' parameter tables are
generated from them); :func:`parse_parameters` applies defaults and overrides through the
same parsers, as the nodes do at start-up, so the replay of a recording
(:mod:`msm_ros.bag.replay`) builds the controller exactly as the node did.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from msm_ros.errors import ConfigError
from msm_ros.physics.casimir import FORMS, Casimir, check_bounded, make_casimir
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.authority import parse_source
from msm_ros.servo.sensor import Mounting

__all__ = ['Spec', 'controller_specs', 'simulator_specs', 'sensor_specs', 'field_specs',
           'logger_specs', 'allocator_specs',
           'parse_parameters', 'finite', 'positive', 'non_negative', 'limit', 'count',
           'integer_range', 'number_range', 'one_of', 'vector3', 'topics', 'STRING_ARRAY',
           'EmptyArray',
           'COMPRESSIONS', 'parameters_json', 'parameters_from_json', 'numbers',
           'controller_casimir', 'check_controller']



@dataclass(frozen=True)
class EmptyArray:
    """The default of an array parameter that starts empty: rclpy declares it by type,
    ``Parameter.Type.<name>`` (:mod:`msm_ros.nodes.parameters` maps it)."""

    name: str


#: Default of a string-array parameter with no values.
STRING_ARRAY = EmptyArray('STRING_ARRAY')
#: Chunk compressions of the MCAP writer (msm_ros.bag.writer.COMPRESSIONS, repeated here so
#: that this module does not import the mcap package).
COMPRESSIONS = ('zstd', 'lz4', 'none')
_INT_MAX = 2 ** 63 - 1


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, description (with units), parser and ranges.

    ``floating_point_range``/``integer_range`` (inclusive bounds) are shown in the
    parameter descriptor; the parser enforces them (and may enforce more: ``constraints``
    says what in words).
    """

    name: str
    default: Any
    description: str
    parse: Callable[[Any], Any] = lambda value: value
    read_only: bool = False
    constraints: str = ''
    floating_point_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None

    def check(self, raw: Any) -> Any:
        """``raw`` parsed, and within the declared range (as rclpy checks it on a node).

        Raises:
            ValueError: with the reason (TypeError for a value of the wrong type).
        """
        value = self.parse(raw)
        bounds = self.integer_range or self.floating_point_range
        if bounds is not None and not bounds[0] <= value <= bounds[1]:
            raise ValueError(f'must be in [{bounds[0]}, {bounds[1]}], got {value}')
        return value


# -- validators: each returns the parsed value or raises ValueError naming it ---------------
def _number(value: float) -> float:
    """``value`` as a float; a bool is refused (Python takes True for 1, a parameter must not)."""
    if isinstance(value, bool):
        raise ValueError(f'must be a number, got {value}')
    return float(value)


def finite(value: float) -> float:
    value = _number(value)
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


def limit(value: float) -> float:
    """A limit: ≥ 0, NaN rejected; 0 or inf switches it off."""
    value = _number(value)
    if math.isnan(value) or value < 0.0:
        raise ValueError(f'must be >= 0 (0 or inf = off), got {value}')
    return value


def integer_range(low: int, high: int = _INT_MAX) -> Callable[[int], int]:
    def parse(value: int) -> int:
        if not low <= int(value) <= high:
            raise ValueError(f'must be in [{low}, {high}], got {value}' if high < _INT_MAX
                             else f'must be >= {low}, got {value}')
        return int(value)
    return parse


count = integer_range(1)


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


def numbers(value: Sequence[float]) -> list[float]:
    """A non-empty list of finite numbers."""
    values = [finite(v) for v in value]
    if not values:
        raise ValueError('needs at least one number, got none')
    return values


def topics(value: Sequence[str] | None) -> list[str]:
    names = list(value or [])
    if any(not name for name in names):
        raise ValueError('topic names must not be empty')
    return names


# -- the nodes' parameters ---------------------------------------------------------------
_RELIABILITY = one_of('best_effort', 'reliable')
_DEPTH = (1, 1000)
_MIB = 1 << 20


def _inertia(frame: str, *, read_only: bool = False) -> Spec:
    return Spec('inertia', [10.0, 5.0, 1.0],
                'Inertia tensor σ, kg·m²: 3 principal moments or 9 entries (row-major, '
                f'symmetric positive definite) in the {frame}', InertiaTensor.from_values,
                read_only=read_only)


def _sensor_to_body(what: str) -> Spec:
    return Spec('sensor_to_body', [0.0, 0.0, 0.0, 1.0], f'Rotation R of the {what} frame '
                'into the body frame, ω_body = R ω_sensor: quaternion x, y, z, w',
                Mounting.from_quaternion, read_only=True)


def _command_source(topics: str) -> Spec:
    """``command_source`` of a node that acts on ``topics`` (:mod:`msm_ros.servo.authority`)."""
    return Spec('command_source', '', f'The one node whose {topics} is used: /namespace/name, '
                'or name (any namespace); empty = the first publisher seen. A second '
                'publisher, or only another one, blocks (zero torque, /diagnostics ERROR '
                'naming every publishing node) until it is gone', parse_source)


def controller_specs() -> list[Spec]:
    """The parameters of ``msm_controller`` (:mod:`msm_ros.servo.pipeline`)."""
    return [
        _inertia('frame inertia_frame'),
        Spec('inertia_frame', 'body', 'Frame inertia is given in: body, or sensor (rotated '
             'to the body frame with sensor_to_body)', one_of('body', 'sensor'),
             read_only=True, constraints='body | sensor'),
        Spec('gain', 0.1, "The paper's 2kC'(L²), s: > 0 aligns L with the major principal "
             'axis, < 0 with the minor one (casimir constant); the amplitude of 2kC\' '
             '(casimir tanh)', finite),
        Spec('casimir', 'constant', "Form of the Casimir C(L²) whose 2kC'(L²) the torque "
             'uses (msm_ros.physics.casimir): constant (= gain), polynomial '
             "(2kC' = Σ casimir_coefficients[i]·(L²)ⁱ) or tanh (2kC' = gain·tanh((L_ref² − "
             'L²)/(2 L_ref w)), L_ref = casimir_reference_momentum, w = casimir_width)',
             one_of(*FORMS), constraints=' | '.join(FORMS)),
        Spec('casimir_coefficients', [0.1], "casimir polynomial: cᵢ of 2kC'(L²) = Σ cᵢ "
             '(L²)ⁱ, lowest power first, in s/(N·m·s)²ⁱ', numbers),
        Spec('casimir_reference_momentum', 1.0, "casimir tanh: L_ref, the |L| where 2kC' "
             'changes sign (gain > 0 attracts |L| there), N·m·s', positive,
             floating_point_range=(0.0, math.inf)),
        Spec('casimir_width', 0.1, "casimir tanh: w, the |L| half-width of 2kC\'s sign "
             'change, N·m·s', positive, floating_point_range=(0.0, math.inf)),
        Spec('energy_conserving_hold', False, 'Project τ so that, held for hold_period, it '
             'does no work on the predicted body (msm_ros.physics.sampled_data): no '
             'sampled-data H drift', bool),
        Spec('hold_period', 0.0, 'Hold interval the wrench is applied for, s (the simulator '
             'control_period); 0 = from the stamps: the interval since the previous sample '
             '(none for the first one of a stream)', non_negative,
             floating_point_range=(0.0, 10.0)),
        Spec('hold_step', 0.0, 'Integration step of the hold prediction, s (the simulator '
             'dt for an exact match); 0 = one step per hold period', non_negative,
             floating_point_range=(0.0, 10.0)),
        Spec('imu_frame_id', 'body', 'frame_id expected on imu (the sensor frame); empty '
             'accepts any', str, read_only=True),
        Spec('body_frame_id', 'body', 'frame_id of the published wrench', str, read_only=True),
        _sensor_to_body('IMU'),
        Spec('gyro_bias', [0.0, 0.0, 0.0], 'Gyro bias subtracted from ω, rad/s, sensor frame',
             vector3),
        Spec('estimate_bias_at_rest', False, 'When set (at start-up or later) the body is '
             'known to be at rest: average rest_bias_samples samples into gyro bias, '
             'publishing zero torque meanwhile', bool),
        Spec('rest_bias_samples', 200, 'Samples averaged by estimate_bias_at_rest', count,
             integer_range=(1, _INT_MAX)),
        Spec('lowpass_cutoff_hz', 0.0, 'First-order low-pass cutoff on ω, Hz; 0 = off. Adds '
             'a delay ≈ 1/(2π f_c) s', non_negative, floating_point_range=(0.0, 1e4)),
        Spec('torque_limit', 0.0, '|τ| limit, N·m, applied by scaling the norm (τ·ω = 0 '
             'kept); 0 or inf = off', limit, floating_point_range=(0.0, math.inf)),
        Spec('slew_rate_limit', 0.0, '|dτ/dt| limit, N·m/s; 0 or inf = off', limit,
             floating_point_range=(0.0, math.inf)),
        Spec('imu_timeout', 0.5, 'Watchdog: no imu for this long (s) publishes zero torque '
             'once', positive, floating_point_range=(1e-3, 60.0)),
        Spec('max_angular_rate', 100.0, 'Largest plausible |ω| component, rad/s; larger '
             'samples are rejected', positive, floating_point_range=(1e-3, 1e4)),
        Spec('imu_qos_reliability', 'best_effort', 'imu subscription reliability '
             '(sensor-data QoS by default)', _RELIABILITY, read_only=True,
             constraints='best_effort | reliable'),
        Spec('imu_qos_depth', 5, 'imu subscription keep-last depth', integer_range(*_DEPTH),
             read_only=True, integer_range=_DEPTH),
        Spec('wrench_qos_reliability', 'reliable', 'wrench publisher reliability',
             _RELIABILITY, read_only=True, constraints='best_effort | reliable'),
        Spec('wrench_qos_depth', 10, 'wrench publisher keep-last depth',
             integer_range(*_DEPTH), read_only=True, integer_range=_DEPTH),
        Spec('diagnostics_period', 1.0, '/diagnostics period, s', positive, read_only=True,
             floating_point_range=(0.01, 60.0)),
        Spec('actuation', 'torque', 'torque (publish the MSM torque on wrench) or '
             'magnetorquer (also subscribe imu/mag, tesla, frame imu_frame_id, and publish '
             'magnetorquer/dipole, A·m², body frame: the workless projection of the torque '
             'on B × ω; wrench then carries m × B_measured)', one_of('torque', 'magnetorquer'),
             read_only=True, constraints='torque | magnetorquer'),
        Spec('dipole_limit', 0.0, 'magnetorquer: bound on each body-axis dipole component, '
             'A·m², applied by one common factor (the torque keeps its direction); 0 or inf '
             '= off', limit, floating_point_range=(0.0, math.inf)),
        Spec('bdot_gain', 0.0, 'magnetorquer: > 0 commands B-dot detumbling m = −k dB/dt '
             'instead of the MSM, k in A·m²·s/T, dB/dt from successive imu/mag samples (body '
             'frame), for comparison: it dissipates H; 0 = the MSM', non_negative,
             floating_point_range=(0.0, math.inf)),
        _command_source('imu (and imu/mag)'),
    ]


def controller_casimir(values: Mapping[str, Any]) -> Casimir:
    """The Casimir of parsed controller parameters, checked to keep τ_servo bounded on what
    the input guard lets through: |ω| ≤ √3·max_angular_rate, |L| ≤ I_max·|ω|.

    Raises:
        ConfigError: with the reason (an unusable coefficient, an unbounded torque).
    """
    casimir = make_casimir(values['casimir'], gain=values['gain'],
                           coefficients=values['casimir_coefficients'],
                           reference_momentum=values['casimir_reference_momentum'],
                           width=values['casimir_width'])
    rate = math.sqrt(3.0) * values['max_angular_rate']
    check_bounded(casimir, float(values['inertia'].principal_moments[-1]) * rate, rate)
    return casimir


def check_controller(values: Mapping[str, Any]) -> None:
    """The checks that span several controller parameters (:func:`controller_casimir`).

    Raises:
        ConfigError: with the reason.
    """
    controller_casimir(values)


def simulator_specs() -> list[Spec]:
    """The parameters of ``simulator``, including :func:`sensor_specs`."""
    return [
        _inertia('body frame', read_only=True),
        Spec('initial_angular_momentum', [1.0, 0.1, 0.1],
             'L(0) in the body frame, N·m·s', vector3, read_only=True),
        Spec('mode', 'lockstep', 'lockstep (wait for the wrench of each sample) or realtime '
             '(wall-clock paced, torque held from the latest wrench)',
             one_of('lockstep', 'realtime'), read_only=True, constraints='lockstep | realtime'),
        Spec('model', 'reduced', 'reduced (L, eq. MPdotL) or canonical (Euler angles and '
             'conjugate momenta (χ, p), eq022; msm_ros.physics.canonical)',
             one_of('reduced', 'canonical'), read_only=True, constraints='reduced | canonical'),
        Spec('dt', 0.1, 'Integration step bound, s (Gauss–Legendre order 4)', positive,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('control_period', 0.1, 'Sample and zero-order-hold period, s', positive,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('duration', 0.0, 'Sim time to run, s; 0 runs forever', non_negative,
             read_only=True, floating_point_range=(0.0, math.inf)),
        Spec('real_time_factor', 1.0, 'realtime mode: sim seconds per wall second', positive,
             floating_point_range=(1e-3, 1e3)),
        Spec('lockstep_timeout', 1.0, 'lockstep: wall seconds to wait for a wrench before '
             'stepping with zero torque', positive, floating_point_range=(1e-3, 60.0)),
        Spec('wrench_timeout', 0.5, 'realtime: wall seconds (steady clock) without a command '
             '(wrench, joint_commands or magnetorquer/dipole, by actuation) after which the '
             'held torque drops to zero until the next one, like the command timeouts of '
             "ros2_control's controllers (diff_drive_controller cmd_vel_timeout, also 0.5 s); "
             '0 holds the latest command forever', non_negative,
             floating_point_range=(0.0, 3600.0)),
        Spec('body_frame_id', 'body', 'frame_id of imu, and the only one accepted on wrench',
             str, read_only=True),
        *sensor_specs(),
        Spec('actuation', 'wrench', 'What drives the body: wrench (the torque of wrench), '
             'motors (joint_commands through the motor model joints, actuator_axes, '
             'actuator_limits; lockstep pairs them by stamp) or magnetorquer '
             '(magnetorquer/dipole m, A·m², body frame, in the true field: τ = m × B; the '
             'field sample goes out on imu/mag)', one_of('wrench', 'motors', 'magnetorquer'),
             read_only=True, constraints='wrench | motors | magnetorquer'),
        *_actuator_set_specs('motors: the simulated motors, which may differ from the '
                             "allocator's (a mounting error). "),
        *field_specs(),
        _command_source('command (wrench, joint_commands or magnetorquer/dipole)'),
    ]


def field_specs() -> list[Spec]:
    """The simulator's geomagnetic field (a tilted dipole along a circular orbit,
    :class:`~msm_ros.physics.geomagnetic.DipoleOrbitField`) and its magnetometer."""
    return [
        Spec('orbit_altitude', 500e3, 'magnetorquer: circular orbit altitude, m', positive,
             read_only=True, floating_point_range=(1e3, 1e8)),
        Spec('orbit_inclination', 51.6, 'magnetorquer: orbit inclination, degrees',
             number_range(0.0, 180.0), read_only=True, floating_point_range=(0.0, 180.0)),
        Spec('field_strength', 3.12e-5, 'magnetorquer: equatorial surface field B₀ of the '
             'dipole, T', positive, read_only=True, floating_point_range=(1e-9, 1.0)),
        Spec('dipole_tilt', 9.4, 'magnetorquer: tilt of the dipole axis from the rotation '
             'axis, degrees (0 with inclination 0: a constant field, see docs/actuation.md)',
             number_range(0.0, 180.0), read_only=True, floating_point_range=(0.0, 180.0)),
        Spec('mag_noise_std', 0.0, 'Magnetometer white noise per sample and axis, T',
             non_negative, read_only=True, floating_point_range=(0.0, math.inf)),
        Spec('mag_bias', [0.0, 0.0, 0.0], 'Magnetometer bias, T, sensor frame', vector3,
             read_only=True),
    ]


def sensor_specs() -> list[Spec]:
    """Options that make the simulator publish like a real IMU and act like a real actuator."""
    unbounded = (0.0, math.inf)
    return [
        Spec('imu_frame_id', '', 'frame_id of imu; empty = body_frame_id (use another name '
             'when sensor_to_body is not the identity)', str, read_only=True),
        _sensor_to_body('simulated IMU'),
        Spec('gyro_noise_std', 0.0, 'Gyro white noise per sample and axis, rad/s',
             non_negative, read_only=True, floating_point_range=unbounded),
        Spec('gyro_bias', [0.0, 0.0, 0.0], 'Gyro bias, rad/s, sensor frame', vector3,
             read_only=True),
        Spec('gyro_quantization', 0.0, 'Gyro resolution, rad/s per LSB; 0 = exact',
             non_negative, read_only=True, floating_point_range=unbounded),
        Spec('imu_rate', 0.0, 'realtime: IMU samples per sim second (each one a step with '
             'the torque held); 0 = one per control_period', non_negative, read_only=True,
             floating_point_range=(0.0, 1e5)),
        Spec('dropout_probability', 0.0, 'realtime: probability that a sample is lost',
             number_range(0.0, 1.0), read_only=True, floating_point_range=(0.0, 1.0)),
        Spec('latency', 0.0, 'realtime: transport delay of imu, s (whole IMU periods)',
             non_negative, read_only=True, floating_point_range=unbounded),
        Spec('seed', 0, 'Seed of the noise and dropout generator', integer_range(0),
             read_only=True, integer_range=(0, _INT_MAX)),
        Spec('actuator_torque_limit', 0.0, 'Actuator saturation of |τ|, N·m; 0 = none',
             non_negative, read_only=True, floating_point_range=unbounded),
        Spec('actuator_time_constant', 0.0, 'Actuator first-order lag, s; 0 = none',
             non_negative, read_only=True, floating_point_range=unbounded),
        Spec('viscous_friction', 0.0, 'Viscous friction c, N·m·s: τ_f = −c ω is added to '
             'the applied torque (breaks H conservation)', non_negative, read_only=True,
             floating_point_range=unbounded),
    ]


def logger_specs() -> list[Spec]:
    """The parameters of ``mcap_logger`` (executable ``msm_logger``)."""
    return [
        Spec('topics', STRING_ARRAY, 'Topics to record (names as given, relative names '
             'resolved in the node namespace); empty records every topic with a publisher, '
             'including ones that appear later', topics, read_only=True),
        Spec('output', 'recording.mcap', 'A .mcap file, or a bag directory that gets '
             '<name>_0.mcap, <name>_1.mcap… and metadata.yaml', str, read_only=True),
        Spec('compression', 'zstd', 'Chunk compression: ' + ' | '.join(COMPRESSIONS),
             one_of(*COMPRESSIONS), read_only=True, constraints=' | '.join(COMPRESSIONS)),
        Spec('chunk_size', _MIB, 'Uncompressed bytes per chunk', integer_range(0),
             read_only=True, integer_range=(0, _INT_MAX)),
        Spec('split_size', 0, 'Start a new file after this many bytes; 0 never',
             integer_range(0), read_only=True, integer_range=(0, _INT_MAX)),
        Spec('split_duration', 0.0, 'Start a new file after this many seconds of '
             'log time; 0 never', non_negative, read_only=True,
             floating_point_range=(0.0, math.inf)),
        Spec('queue_depth', 10000, 'Subscription history depth (keep last): the messages '
             'that may arrive between two drains without loss', count, read_only=True,
             integer_range=(1, _INT_MAX)),
        Spec('drain_period', 0.005, 'Wall seconds between two takes of everything queued',
             positive, read_only=True, floating_point_range=(1e-4, 1.0)),
        Spec('discovery_period', 0.5, 'Wall seconds between topic discovery passes',
             positive, read_only=True, floating_point_range=(0.01, 60.0)),
        Spec('flush_period', 1.0, 'Wall seconds between two closes of the open chunk, '
             'whatever chunk_size is: the most a SIGKILL loses (with fsync, a power cut '
             'too); 0 never (only full chunks are written)', non_negative, read_only=True,
             floating_point_range=(0.0, 3600.0)),
        Spec('fsync', False, 'fsync the file at every flush and on close (power-loss '
             'safety; one disk sync per flush_period)', bool, read_only=True),
    ]


def parse_parameters(specs: Iterable[Spec], overrides: Mapping[str, Any] | None = None, *,
                     check: Callable[[Mapping[str, Any]], None] | None = None
                     ) -> dict[str, Any]:
    """Defaults of ``specs`` with ``overrides`` (raw values, as in a params file), parsed,
    then ``check`` (e.g. :func:`check_controller`) on all of them.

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
    """The record of a node's parameters: every raw value, the names just set and the stamp
    (ns) of the last sample accepted before they took effect (None: before any), as JSON
    (what ``msm_controller`` publishes on ``~/parameters``; inf/NaN as JSON's Infinity/NaN)."""
    return json.dumps({'node': node, 'parameters': {k: _plain(v) for k, v in raw.items()},
                       'changed': sorted(changed), 'after_stamp_ns': after_stamp_ns})


def parameters_from_json(text: str) -> tuple[dict[str, Any], set[str], int | None]:
    """The raw values, the changed names and ``after_stamp_ns`` of a
    :func:`parameters_json` record.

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


def _names(value: Sequence[str]) -> list[str]:
    names = [str(name) for name in value]
    if not names or any(not name for name in names) or len(set(names)) != len(names):
        raise ValueError(f'needs one or more distinct, non-empty names, got {names}')
    return names


def _numbers(value: Sequence[float]) -> list[float]:
    numbers = [finite(v) for v in value]
    if not numbers:
        raise ValueError('needs at least one number')
    return numbers


def _bounds(value: Sequence[float]) -> list[float]:
    bounds = _numbers(value)
    if any(b <= 0.0 for b in bounds):
        raise ValueError(f'must all be > 0, got {bounds}')
    return bounds


def _booleans(value: Sequence[bool]) -> list[bool]:
    flags = list(value or [])
    if not all(isinstance(flag, bool) for flag in flags):
        raise ValueError(f'must be booleans, got {flags}')
    return flags


def _actuator_set_specs(whose: str, saturation: str = 'each one clips on its own') -> list[Spec]:
    """``joints``, ``actuator_axes`` and ``actuator_limits`` of an actuator set."""
    return [
        Spec('joints', ['motor_x', 'motor_y', 'motor_z'], whose + 'Actuator (joint) names, '
             'N of them: the order of commands and of joint_commands', _names, read_only=True),
        Spec('actuator_axes', [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
             whose + 'Body-frame torque per unit command of each actuator, N·m: the 3 × N '
             'matrix A row major (x row, y row, z row; column i = actuator i)', _numbers,
             read_only=True),
        Spec('actuator_limits', [1.0, 1.0, 1.0], whose + 'Bound on |command| of each '
             f'actuator (N values, or one for all), in command units; {saturation}', _bounds,
             read_only=True),
    ]


def allocator_specs() -> list[Spec]:
    """The parameters of ``allocator`` (executable ``msm_allocator``,
    :mod:`msm_ros.servo.allocation_stage`): N actuators named by ``joints``."""
    return [
        *_actuator_set_specs('', 'saturation scales all commands by one factor (τ·ω = 0 '
                             'kept)'),
        Spec('available', EmptyArray('BOOL_ARRAY'), 'N booleans, false = failed actuator '
             '(dropped, the others re-allocated on the next wrench); empty = all available',
             _booleans),
        Spec('body_frame_id', 'body', 'frame_id expected on wrench (others are ignored, '
             'counted); empty accepts any', str, read_only=True),
        Spec('diagnostics_period', 1.0, '/diagnostics period, s', positive, read_only=True,
             floating_point_range=(0.01, 60.0)),
        _command_source('wrench'),
    ]
