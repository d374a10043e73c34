# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The vectorized campaign runner: B closed loops advanced together by the batch core.

:func:`run_batch` runs each :class:`~msm_ros.campaign.schema.Case` as the nodes run it in
lockstep (gyro, delay line, the controller's law of eq. tau.servo.L with its limits and hold or
the magnetorquer projection, the plant over the period), one array program per group of cases
sharing period, dt, actuation, hold and delay. A body's arithmetic never depends on the other
rows, so any partition gives the same bits. The loop and the metrics: docs/campaigns.md (The two
engines).
"""

from __future__ import annotations

import math
import operator
from collections import deque
from collections.abc import Callable, Sequence
from itertools import chain, repeat
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from msm_ros.campaign.loop import Loops, control_periods, plant_steps
from msm_ros.campaign.noise import pcg64_states
from msm_ros.campaign.schema import ACTUATIONS, ALIGNED_DEG, RESULT_FIELDS, SPACE_FIELDS, Case
from msm_ros.environment.geomagnetic import DipoleOrbitField, rotate_inverse_batch
from msm_ros.errors import ConfigError, InertiaError
from msm_ros.jit import PARALLEL_LOCK, compiled
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque
from msm_ros.physics.plant import HeldTorqueField, RigidBodyBatch, substeps
from msm_ros.physics.rigid_body import InertiaTensor, cross
from msm_ros.servo.limits import limit_norms
from msm_ros.servo.magnetorquer import MagnetorquerLaw
from msm_ros.servo.sensor import GyroModel, Mounting
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.parameters import simulator_specs
from msm_ros.typing import Array, Vector3
from msm_ros.units import NS_PER_S

__all__ = ['run_batch', 'check_case', 'NOISE_BLOCK']

#: Control periods of gyro noise drawn at once per body (the same stream as one draw each).
NOISE_BLOCK = 64
#: Body-periods of a noise block and of a compiled chunk, above NOISE_BLOCK (16 MB a float).
CHUNK_VALUES = 2 ** 21


_DEFAULT = Case()


def _fail(field: str, value: object, reason: str) -> ConfigError:
    return ConfigError(f'campaign case field {field} = {value!r}: {reason}')


_SPACE = operator.attrgetter(*SPACE_FIELDS)
_SPACE_DEFAULTS = _SPACE(_DEFAULT)


def _space_defaults(case: Case) -> bool:
    return bool(_SPACE(case) == _SPACE_DEFAULTS)


def check_case(case: Case) -> None:
    """Raise :class:`ConfigError` naming the field of ``case`` that a campaign cannot run."""
    if not _space_defaults(case):
        name = next(n for n in SPACE_FIELDS if getattr(case, n) != getattr(_DEFAULT, n))
        raise _fail(name, getattr(case, name), 'the batch engine runs the circular orbit, '
                    'the dipole and no disturbance; use --engine scalar')
    for name in _NUMBERS:
        if not isinstance(getattr(case, name), int | float):
            raise _fail(name, getattr(case, name), 'must be a number')
    for name in ('control_period', 'dt', 'duration'):
        value = getattr(case, name)
        if not (math.isfinite(value) and value > 0.0):
            raise _fail(name, value, 'must be finite and > 0 s')
    for name in ('gain', 'gyro_noise_std', 'latency', 'torque_limit', 'dipole_limit'):
        value = getattr(case, name)
        if not math.isfinite(value) or (name != 'gain' and value < 0.0):
            raise _fail(name, value, 'must be finite' + ('' if name == 'gain' else ' and >= 0'))
    if case.actuation not in ACTUATIONS:
        raise _fail('actuation', case.actuation, f'must be one of {", ".join(ACTUATIONS)}')
    if case.actuation == 'magnetorquer' and case.torque_limit:
        raise _fail('torque_limit', case.torque_limit, 'does not apply to actuation '
                    'magnetorquer (the controller limits the dipole: dipole_limit)')
    if case.actuation == 'wrench' and case.dipole_limit:
        raise _fail('dipole_limit', case.dipole_limit, 'applies to actuation magnetorquer only')
    if not (isinstance(case.seed, int) and case.seed >= 0):
        raise _fail('seed', case.seed, 'must be an integer >= 0')
    for name in ('inertia', 'model_inertia', 'initial_angular_momentum', 'gyro_bias',
                 'mounting_error'):
        value = getattr(case, name)
        if value is None and name == 'model_inertia':
            continue
        try:
            x, y, z = (float(v) for v in value)
        except (TypeError, ValueError):
            raise _fail(name, value, 'needs 3 finite numbers') from None
        if not math.isfinite(x + y + z):
            raise _fail(name, value, 'needs 3 finite numbers')
        if name.endswith('inertia') and not min(x, y, z) > 0.0:
            raise _fail(name, value, 'principal moments must be > 0 kg·m²')


#: The columns :class:`_Columns` keeps: numbers, then 3-vectors.
_NUMBERS = ('control_period', 'dt', 'duration', 'gain', 'gyro_noise_std', 'latency',
            'torque_limit', 'dipole_limit')
_VECTORS = ('inertia', 'initial_angular_momentum', 'gyro_bias', 'mounting_error')
_OTHERS = ('model_inertia', 'actuation', 'energy_conserving_hold', 'seed')


def _vector_column(values: list[Any]) -> Array | None:
    """``values`` as (n, 3) floats, or None when one of them is not 3 numbers.

    ``np.fromiter`` of the flattened values (3 × quicker than ``np.array`` of the tuples)
    converts each as ``float()`` does, as :func:`check_case` does, but None to NaN (which
    the finite check refuses): None here means check_case refuses one of them.
    """
    try:
        if set(map(len, values)) == {3}:
            return np.fromiter(chain.from_iterable(values), float, 3 * len(values)).reshape(-1, 3)
    except (TypeError, ValueError):
        pass
    return None


class _Columns:
    """The cases' fields as arrays, a row per case (:meth:`read`).

    One pass over the cases, then numpy: ``runnable`` is :func:`check_case` of them all
    (False: let check_case name the field), true of any subset (:meth:`take`) too.
    """

    def __init__(self, columns: dict[str, Array], model: list[Vector3 | None],
                 actuation: list[str], hold: list[bool], seeds: list[int]) -> None:
        self.columns, self.model, self.actuation, self.hold = columns, model, actuation, hold
        self.seeds, self.runnable = seeds, False

    @classmethod
    def read(cls, cases: Sequence[Case]) -> _Columns:
        """The fields of ``cases`` (numbers as numpy infers them, vectors as floats), checked."""
        fields = list(map(vars, cases))  # a frozen dataclass: its fields are its __dict__
        model, actuation, hold, seeds = ([f[name] for f in fields] for name in _OTHERS)
        columns = {name: np.array([f[name] for f in fields]) for name in _NUMBERS}
        table = cls(columns, model, actuation, hold, seeds)
        for name in _VECTORS:
            column = _vector_column([f[name] for f in fields])
            if column is None:
                return table  # not runnable: check_case names the field
            columns[name] = column
        table.runnable = table._check([[f[name] for f in fields] for name in SPACE_FIELDS])
        return table

    def _check(self, space: list[list[object]]) -> bool:
        """:func:`check_case` of every case, as arrays; ``space``: each SPACE_FIELDS column."""
        c, count = self.columns, len(self.seeds)
        if any(c[n].dtype.kind not in 'biuf' for n in _NUMBERS):
            return False
        inf = math.inf
        positive = [c[n] for n in ('control_period', 'dt', 'duration')] + [c['inertia']]
        nonnegative = [c[n] for n in _NUMBERS[4:]]
        finite = [c['gain'], c['initial_angular_momentum'], c['gyro_bias'], c['mounting_error']]
        wrench = np.array([a == 'wrench' for a in self.actuation], dtype=bool)
        magnetic = np.array([a == 'magnetorquer' for a in self.actuation], dtype=bool)
        models = [m for m in self.model if m is not None]
        return bool(all(((v > 0.0) & (v < inf)).all() for v in positive)
                    and all(((v >= 0.0) & (v < inf)).all() for v in nonnegative)
                    and all(np.isfinite(v).all() for v in finite)
                    and ((wrench & (c['dipole_limit'] == 0.0))
                         | (magnetic & (c['torque_limit'] == 0.0))).all()
                    and all(type(seed) is int and seed >= 0 for seed in self.seeds)
                    and self._positive_vectors(models)
                    and all(column.count(default) == count  # C's loop, not Python's
                            for column, default in zip(space, _SPACE_DEFAULTS, strict=True)))

    @staticmethod
    def _positive_vectors(vectors: list[Vector3]) -> bool:
        if not vectors:
            return True
        array = np.array(vectors)
        return bool(array.dtype.kind in 'biuf' and array.shape == (len(vectors), 3)
                    and ((array > 0.0) & (array < math.inf)).all())

    def take(self, rows: list[int]) -> _Columns:
        """The columns of the cases ``rows``, numbers and vectors as floats."""
        def pick(values: list[Any]) -> list[Any]:
            return [values[i] for i in rows]
        taken = _Columns({n: np.asarray(v[rows], dtype=float) for n, v in self.columns.items()},
                         pick(self.model), pick(self.actuation), pick(self.hold),
                         pick(self.seeds))
        taken.runnable = self.runnable
        return taken

    def groups(self) -> dict[tuple[object, ...], list[int]]:
        """The rows of each group: cases sharing period, dt, actuation, hold and delay."""
        period = self.columns['control_period'].astype(float)
        delay = np.round(self.columns['latency'] / period)  # half to even, as round()
        groups: dict[tuple[object, ...], list[int]] = {}
        keys = zip(period.tolist(), self.columns['dt'].tolist(), self.actuation, self.hold,
                   delay.tolist(), strict=True)
        for index, key in enumerate(keys):
            groups.setdefault(key, []).append(index)
        return groups


def run_batch(cases: Sequence[Case]) -> list[dict[str, float]]:
    """Run ``cases`` vectorized; one dict of :data:`RESULT_FIELDS` per case, in order.

    Raises:
        ConfigError: a case a campaign cannot run (:func:`check_case`), naming the field,
            before any run starts.
    """
    if not cases:
        return []
    table = _Columns.read(cases)
    if not table.runnable:
        for case in cases:
            check_case(case)
    results: list[dict[str, float]] = [{} for _ in cases]
    for indices in table.groups().values():
        group = _Group([cases[i] for i in indices], table.take(indices))
        for index, row in zip(indices, group.run(), strict=True):
            results[index] = row
    return results


class _Noise:
    """Each body's gyro noise from its own stream, ``default_rng(seed)``, a block at a time.

    ``normal(0, std, (K, 3))`` is the stream of K draws ``normal(0, std, 3)``. A block, and
    the compiled loop's chunk, is :data:`NOISE_BLOCK` periods or more, up to the run's length
    within :data:`CHUNK_VALUES` body-periods. One Generator takes each body's state in turn
    (:func:`~msm_ros.campaign.noise.pcg64_states`): a Generator per body would cost ~12 µs.
    """

    def __init__(self, std: Array, seeds: Sequence[int], periods: int) -> None:
        count = len(std)
        self.noisy = np.flatnonzero(std > 0.0)
        self.rows = np.full(count, -1, dtype=np.int64)  # each body's row of the block
        self.rows[self.noisy] = np.arange(len(self.noisy))
        self.states = pcg64_states([seeds[i] for i in self.noisy.tolist()])
        self.generator = np.random.Generator(np.random.PCG64(0))
        self.std = std[self.noisy, None, None]
        self.length = min(periods, max(NOISE_BLOCK, CHUNK_VALUES // max(count, 1)))
        self.left = periods  # periods not yet drawn
        self.block = np.zeros((len(self.noisy), self.length, 3))
        self.noise = np.zeros((count, 3))
        self.next = self.length

    def fill(self) -> Array:
        """The noise of the next :attr:`length` periods, (noisy bodies, length, 3)."""
        generator, states = self.generator, self.states
        bits = generator.bit_generator
        self.left -= self.length
        for index, row in enumerate(self.block):
            bits.state = states[index]
            generator.standard_normal(out=row)
            if self.left > 0:  # a later block goes on from here
                states[index] = bits.state
        self.block *= self.std
        self.block += 0.0  # normal(0, s) is 0 + s·z: the same bits, -0.0 included
        self.next = 0
        return self.block

    def draw(self) -> Array | None:
        """The noise of the next sample, (B, 3) (zero rows for noiseless bodies), or None.

        The array is reused: the next draw overwrites it.
        """
        if not self.states:
            return None
        if self.next == self.length:
            self.fill()
        self.noise[self.noisy] = self.block[:, self.next]
        self.next += 1
        return self.noise


#: cos(ALIGNED_DEG), and a margin in which the angle itself decides: d(angle)/d(cos) is
#: -3283 °/1 there, so 1e-9 of cosine is 3e-6° against arccos's round-off of ~1e-15°.
_ALIGNED_COSINE, _COSINE_MARGIN = math.cos(math.radians(ALIGNED_DEG)), 1e-9


def _angle(cosines: Array) -> Array:
    """The alignment angle, degrees, of the kernel's |L·e_t|/|L|: numpy's arccos."""
    angles: Array = np.degrees(np.arccos(np.clip(cosines, 0.0, 1.0)))
    return angles


def _inertia(moments: Array, name: str) -> InertiaTensor:
    """The batch σ of principal ``moments`` (B, 3), kg·m², of the case field ``name``."""
    try:
        return InertiaTensor.principal(moments)
    except InertiaError as err:
        raise ConfigError(f'campaign case field {name}: {err}') from err


def _keep_larger(peak: Array, square: Array, vectors: Array, mask: NDArray[np.bool_]) -> None:
    """Keep, per row of ``peak``, the longest of it and ``vectors``.

    Replace the rows of ``peak`` (B, 3), of squared norms ``square``, by the rows of ``vectors``
    that are longer (where ``mask``).
    """
    length = np.einsum('bi,bi->b', vectors, vectors)
    larger = mask & (length > square)
    if larger.any():
        peak[larger], square[larger] = vectors[larger], length[larger]


class _Group:
    """The closed loops of one group: the plant, the sensors, the law and the metrics."""

    def __init__(self, cases: Sequence[Case], table: _Columns | None = None) -> None:
        """``table``: the columns of ``cases`` (:class:`_Columns`), when the caller has them."""
        if table is None:
            table = _Columns.read(cases).take(list(range(len(cases))))
        first = self.first = cases[0]
        columns = table.columns
        self.period_ns = int(round(first.control_period * NS_PER_S))
        self.period = self.period_ns / NS_PER_S
        self.delay = round(first.latency / first.control_period)
        self.magnetic = first.actuation == 'magnetorquer'
        count = len(table.seeds)
        self.true = _inertia(columns['inertia'], 'inertia')
        exact = all(m is None for m in table.model)
        self.model = self.true if exact else _inertia(np.array(
            [t if m is None else m for t, m in zip(columns['inertia'].tolist(), table.model,
                                                   strict=True)], dtype=float),
            'model_inertia')
        self.gains = columns['gain']
        self.law = MetriplecticLaw(self.model, self.gains)
        self.plant = RigidBodyBatch(self.true, columns['initial_angular_momentum'], first.dt,
                                    attitude=self.magnetic)
        mountings = Rotation.from_rotvec(columns['mounting_error']).as_quat()
        self.gyro = GyroModel(Mounting.from_quaternions(mountings), bias=columns['gyro_bias'])
        self.torque_limit, self.dipole_limit = columns['torque_limit'], columns['dipole_limit']
        simulator = parse_parameters(simulator_specs())  # the orbit model's defaults
        self.orbit = DipoleOrbitField(altitude=simulator['orbit_altitude'],
                                      inclination=math.radians(simulator['orbit_inclination']),
                                      field_strength=simulator['field_strength'],
                                      dipole_tilt=math.radians(simulator['dipole_tilt']))
        self.magnetorquer = MagnetorquerLaw(self.law) if self.magnetic else None
        # math.ceil(round(duration·10⁹) / period_ns), exactly (below 2⁵³ ns)
        nanoseconds = np.round(columns['duration'] * NS_PER_S).astype(np.int64)
        self.steps = np.ceil(nanoseconds.astype(float) / self.period_ns).astype(np.int64)
        self.noise = _Noise(columns['gyro_noise_std'], table.seeds, int(self.steps.max()))
        self.target_rows = np.where(self.gains > 0.0, 2, 0)  # as the law's target
        self.has_target = self.gains != 0.0
        self.settled = np.zeros(count)  # settling_time: the sample after the last not aligned
        self.final_angle = np.full(count, math.nan)
        # the applied τ and commanded m of largest norm so far; |·| as math.hypot at the end
        self.peak_torque, self.peak_dipole = np.zeros((count, 3)), np.zeros((count, 3))
        self.torque_square, self.dipole_square = np.zeros(count), np.zeros(count)
        self.command, self.dipole = np.zeros((count, 3)), np.zeros((count, 3))
        self.pending: deque[Array] = deque()
        self.newton_steps = 0  # the compiled loop's steps by Newton (its fixed point failed)

    def run(self, arrays: bool = False) -> list[dict[str, float]]:
        """Every control period of the longest case, then the metrics of each.

        A wrench group without the hold runs :func:`control_periods` when compiled, else (or
        with ``arrays``) the array program: the same bits (test/campaign/test_campaign_loop.py).
        """
        if self.compiled_loop and not arrays:
            self._run_compiled()
        else:
            self._run_arrays()
        last = int(self.steps.max())
        self._sample_alignment(last)
        return self._results()

    @property
    def compiled_loop(self) -> bool:
        """True when :meth:`run` takes :func:`control_periods`."""
        return (compiled() and not self.magnetic and not self.first.energy_conserving_hold
                and self.plant.method.stages == 2)

    def _run_arrays(self) -> None:
        """The periods as one array program: the sensors, the law and the plant of all bodies."""
        steps = self.steps
        for k in range(int(steps.max())):
            active = k < steps
            self._sample_alignment(k)
            field_true, field_measured = self._fields(k)
            self.pending.append(self.gyro.corrupt(self.plant.angular_velocity,
                                                  self.noise.draw()))
            if len(self.pending) > self.delay:
                self._control(self.pending.popleft(), field_measured)
            applied = (self.command if field_true is None
                       else cross(self.dipole, field_true))
            _keep_larger(self.peak_torque, self.torque_square, applied, active)
            if self.magnetic:
                _keep_larger(self.peak_dipole, self.dipole_square, self.dipole, active)
            self._advance(applied, active)

    def _run_compiled(self) -> None:
        """The periods of a wrench group without the hold, a chunk per :func:`control_periods`.

        A body whose fixed point failed is finished by Newton and goes on in the next call.
        """
        plant, method, steps, noise = self.plant, self.plant.method, self.steps, self.noise
        count, h = substeps(self.period, plant.max_step)
        loops = Loops(plant.momentum, method.stages, self.delay, noise.length)
        mounting = self.gyro.mounting.matrix
        inverse, diagonal, model, gains, rotation, bias = (
            np.ascontiguousarray(a, dtype=float) for a in (
                plant.inertia.inverse, plant.inertia.diagonal_inverse, self.model.matrix,
                np.broadcast_to(self.gains, steps.shape), np.broadcast_to(
                    mounting if mounting.ndim == 3 else np.eye(3), (len(steps), 3, 3)),
                self.gyro.bias))
        target = self.true.principal_axes[np.arange(len(steps)), :, self.target_rows]
        lengths = steps.astype(np.int64)
        periods = int(steps.max())
        for first in range(0, periods, noise.length):
            last = min(first + noise.length, periods)
            block = noise.fill()
            start = np.full(len(steps), first, dtype=np.int64)
            while True:
                with PARALLEL_LOCK:
                    control_periods(first, last, start, lengths, self.delay, inverse,
                                    diagonal, model, gains, rotation, bias, block, noise.rows,
                                    self.torque_limit, target, method.tables,
                                    method.extrapolation, count, h, method.tolerance,
                                    method.max_iterations, loops.momentum, loops.derivatives,
                                    loops.line, loops.command, loops.peak, loops.peak_square,
                                    loops.cosine, loops.failed, loops.failed_period)
                failed = np.flatnonzero(loops.failed >= 0)
                if not failed.size:
                    break
                start[:] = last
                for row in failed.tolist():
                    self._newton(row, loops, count, h)
                    start[row] = loops.failed_period[row] + 1
            self._settle(first, last, loops.cosine)
        plant.momentum, self.peak_torque = loops.momentum, loops.peak

    def _newton(self, row: int, loops: Loops, count: int, h: float) -> None:
        """Finish the period of body ``row`` from its failed substep: Newton, then the kernel."""
        method, inverse = self.plant.method, self.plant.inertia.inverse
        field = HeldTorqueField(self.plant.inertia, loops.command).body(row)
        left = count - int(loops.failed[row])
        while left:
            self.newton_steps += 1
            step = method.step(field, loops.momentum[row].copy(), h)
            loops.momentum[row], loops.derivatives[row] = step.y, step.stage_derivatives
            loops.failed[row] = -1
            plant_steps(row, left - 1, h, True, inverse[row], loops.command[row],
                        method.tables, method.extrapolation, method.tolerance,
                        method.max_iterations, loops.momentum, loops.derivatives, loops.stages,
                        loops.guess, loops.out, loops.failed)
            left = 0 if loops.failed[row] < 0 else left - 1 - int(loops.failed[row])

    def _sample_alignment(self, k: int) -> None:
        """The alignment angle at sample ``k``: settling time and, at the end, final angle."""
        angles = np.degrees(self.true.axis_angles(self.plant.momentum, self.target_rows))
        self._record(k, (angles >= ALIGNED_DEG)[:, None], lambda rows, _: angles[rows])

    def _settle(self, first: int, last: int, cosines: Array) -> None:
        """:meth:`_sample_alignment` of samples ``first`` to ``last`` − 1, chunk at once.

        From the kernel's |L·e_t|/|L|: the angle is ≥ ALIGNED_DEG where the cosine is below
        cos(ALIGNED_DEG) by far more than arccos's round-off; the few cosines near it, and the
        final samples, take the arccos itself.
        """
        chunk = cosines[:, :last - first]
        above = chunk < _ALIGNED_COSINE - _COSINE_MARGIN
        # within the margin (no temporaries of floats): at or below the top, not above
        near = np.flatnonzero((chunk <= _ALIGNED_COSINE + _COSINE_MARGIN) ^ above)
        above.flat[near] = _angle(chunk.flat[near]) >= ALIGNED_DEG
        self._record(first, above, lambda rows, columns: _angle(chunk[rows, columns]))

    def _record(self, first: int, above: NDArray[np.bool_],
                angle: Callable[[NDArray[np.intp], NDArray[np.int64]], Array]) -> None:
        """Settling time and final angle from n samples of whether L is not aligned.

        ``above`` (B, n): the angle ≥ ALIGNED_DEG at samples ``first`` to ``first`` + n − 1;
        a body counts up to its last sample, k = its steps, whose angle (deg) ``angle(rows,
        columns)`` gives.
        """
        samples = np.arange(first, first + above.shape[1])
        above &= samples <= self.steps[:, None]
        rows = np.flatnonzero(above.any(axis=1))
        latest = samples[-1] - np.argmax(above[:, ::-1], axis=1)[rows]  # the last one above
        self.settled[rows] = (latest + 1) * self.period  # settling_time's sample times
        ending = np.flatnonzero((first <= self.steps) & (self.steps <= samples[-1]))
        self.final_angle[ending] = angle(ending, self.steps[ending] - first)

    def _fields(self, k: int) -> tuple[Array | None, Array | None]:
        """B_true (body frame) and the magnetometer's sample at period ``k``; None for wrench."""
        if self.magnetorquer is None:
            return None, None
        inertial = self.orbit.inertial(k * self.period_ns / NS_PER_S).tolist()
        field_true = rotate_inverse_batch(self.plant.quaternion, inertial)
        return field_true, self.gyro.mounting.to_sensor(field_true)

    def _control(self, omega: Array, field_measured: Array | None) -> None:
        """The controller's reply to the gyro sample ``omega``: the dipole or the torque."""
        first, period = self.first, self.period
        if self.magnetorquer is not None and field_measured is not None:
            if first.energy_conserving_hold:
                self.dipole, _ = self.magnetorquer.held_command_batch(
                    omega, field_measured, period=period, max_step=first.dt,
                    dipole_limit=self.dipole_limit)
            else:
                self.dipole, _ = self.magnetorquer.command_batch(
                    omega, field_measured, dipole_limit=self.dipole_limit)
            return
        self.command, _ = limit_norms(self.law.torque(omega), self.torque_limit)
        if first.energy_conserving_hold:
            self.command = energy_conserving_torque(self.model.angular_momentum(omega),
                                                    self.command, self.model, period, first.dt)

    def _advance(self, applied: Array, active: NDArray[np.bool_]) -> None:
        """The plant over one period with ``applied`` held; bodies past their end keep still."""
        self.plant.advance(applied, self.period, active)

    def _results(self) -> list[dict[str, float]]:
        """One dict of :data:`RESULT_FIELDS` per case."""
        plant, nan = self.plant, math.nan
        drift = (plant.energy - plant.initial_energy) / plant.initial_energy
        rates = MetriplecticLaw(self.true, self.gains).decay_rates(plant.initial_energy)
        aligned = self.has_target & (self.final_angle <= ALIGNED_DEG)
        settled = self.has_target & (self.final_angle < ALIGNED_DEG)
        # three lists of floats, not B lists: few objects for the garbage collector to count
        torque = list(map(math.hypot, *self.peak_torque.T.tolist()))
        dipole = (list(map(math.hypot, *self.peak_dipole.T.tolist())) if self.magnetic
                  else [nan] * len(torque))
        columns = {
            'final_L1': plant.momentum[:, 0], 'final_L2': plant.momentum[:, 1],
            'final_L3': plant.momentum[:, 2],
            'final_alignment_deg': np.where(self.has_target, self.final_angle, nan),
            'aligned': aligned.astype(float),
            'time_to_aligned': np.where(settled, self.settled, nan),
            'relative_energy_drift': drift, 'peak_torque': torque, 'peak_dipole': dipole,
            'predicted_decay_rate': rates, 'steps': self.steps.astype(float)}
        values = [np.asarray(columns[name], dtype=float).tolist() for name in RESULT_FIELDS]
        # columns of one length: map and zip in C, no frame per row (~30 % less)
        return list(map(dict, map(zip, repeat(RESULT_FIELDS), zip(*values, strict=True))))
