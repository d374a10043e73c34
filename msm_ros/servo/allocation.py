# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Allocation of the MSM body torque to N torque actuators, keeping τ·ω = 0 (pure numpy).

Actuator i has a body-frame axis a_i (column i of A, 3 × N, N·m per unit command) and a
bound ℓ_i on |u_i|; the commands u deliver τ = A u (N·m, body frame). :class:`Allocator`
gives the minimum-norm u = A_a⁺τ over the available actuators, optionally projected on the
workless reachable torques (given ω), saturated by one common factor so that the delivered
torque stays parallel to the request (the extension of eq. tau.servo.L to any actuator
set). :meth:`ActuatorSet.applied_torque` is the plant side: each actuator clips on its own.
Derivation and measurements: docs/actuation.md#torque-actuators.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.errors import ConfigError
from msm_ros.typing import Array

__all__ = ['ActuatorConfig', 'actuator_config', 'ActuatorSet', 'Allocation', 'Allocator',
           'as_availability', 'axes_of', 'common_scale']


#: Singular values below this fraction of the largest count as zero (rank of A_a).
RANK_TOLERANCE = 1e-9
#: |τ|∞ (N·m) above which a request is allocated normalized (A⁺τ must not overflow).
_HUGE = 1e150


def _read_only(array: Array) -> Array:
    array.setflags(write=False)
    return array


def common_scale(values: Array, limits: Array | float) -> float:
    """The one factor s = min(1, min_i ℓ_i/|v_i|) ∈ (0, 1] that brings every |v_i| within ℓ_i."""
    peak = float(np.max(np.abs(values) / limits)) if np.size(values) else 0.0
    return 1.0 if peak <= 1.0 else 1.0 / peak


@dataclass(frozen=True)
class ActuatorSet:
    """N torque actuators: body-frame axes A (3 × N, N·m per unit command) and limits ℓ (N,).

    Build it with :meth:`from_values`, which validates; the arrays are read-only.
    """

    axes: Array
    limits: Array

    @classmethod
    def from_values(cls, axes: ArrayLike, limits: ArrayLike | float) -> ActuatorSet:
        """Validate A and ℓ.

        Args:
            axes: the 3 × N matrix A (column i = axis of actuator i, N·m per unit command),
                or the same flattened row-major (3N numbers: the x row, the y row, the z row).
            limits: N bounds on |u_i| (> 0, finite), or one number for all.

        Raises:
            ConfigError: a wrong shape or count, a non-finite entry, a zero axis, a limit
                that is not > 0; the message names the value.
        """
        matrix = np.array(axes, dtype=float)
        if matrix.ndim == 1 and matrix.size % 3 == 0 and matrix.size > 0:
            matrix = matrix.reshape(3, -1)
        if matrix.ndim != 2 or matrix.shape[0] != 3 or matrix.shape[1] == 0:
            raise ConfigError(f'actuator_axes must be 3 × N (N ≥ 1) or 3N numbers row-major, '
                              f'got shape {np.shape(axes)}')
        if not np.all(np.isfinite(matrix)):
            raise ConfigError(f'actuator_axes must be finite, got {matrix.tolist()}')
        count = matrix.shape[1]
        zero = [i for i in range(count) if not np.any(matrix[:, i])]
        if zero:
            raise ConfigError(f'actuator_axes column(s) {zero} are zero: such an actuator '
                              'produces no torque')
        bounds = np.array(limits, dtype=float)
        if bounds.ndim == 0:
            bounds = np.full(count, float(bounds))
        if bounds.shape != (count,):
            raise ConfigError(f'actuator_limits needs {count} values (one per axis), '
                              f'got shape {bounds.shape}')
        bad = [float(v) for v in bounds if not 0.0 < v < math.inf]
        if bad:
            raise ConfigError(f'actuator_limits must be finite and > 0, got {bounds.tolist()}')
        return cls(_read_only(matrix), _read_only(bounds))

    @property
    def count(self) -> int:
        """N, the number of actuators."""
        return int(self.axes.shape[1])

    def applied_torque(self, commands: ArrayLike, available: ArrayLike | None = None
                       ) -> tuple[Array, Array]:
        """The plant's torque for ``commands``: A·clip(u, −ℓ, ℓ), N·m, and the clipped mask.

        Each actuator saturates on its own, as real hardware does; unavailable (failed)
        actuators give no torque. A non-finite command raises ConfigError naming it.
        """
        u = np.asarray(commands, dtype=float)
        if u.shape != (self.count,):
            raise ConfigError(f'commands needs {self.count} values, got shape {u.shape}')
        if not np.all(np.isfinite(u)):
            raise ConfigError(f'commands must be finite, got {u.tolist()}')
        clipped = np.abs(u) > self.limits
        u = np.clip(u, -self.limits, self.limits)
        if available is not None:
            u = np.where(as_availability(available, self.count), u, 0.0)
        return self.axes @ u, clipped


def as_availability(available: ArrayLike | None, count: int) -> tuple[bool, ...]:
    """The availability mask as N Python bools (None = all available); ConfigError if bad."""
    if available is None:
        return (True,) * count
    values = list(np.asarray(available).ravel().tolist())
    if len(values) != count:
        raise ConfigError(f'available needs {count} booleans (one per actuator), '
                          f'got {len(values)}: {values}')
    if not all(isinstance(v, bool) or v in (0, 1) for v in values):
        raise ConfigError(f'available must hold booleans, got {values}')
    return tuple(bool(v) for v in values)


@dataclass(frozen=True)
class Allocation:
    """One allocated sample (body frame, N·m; commands in the actuators' units).

    Attributes:
        commands: u, N values, zero for unavailable actuators; |u_i| ≤ ℓ_i always.
        requested: the torque asked for.
        delivered: A u, the torque the commands produce on ideal actuators.
        unallocated: requested − delivered (unreachable part + saturation shortfall).
        unreachable: the part outside what the available set can deliver (workless
            reachable set when ω was given), before saturation.
        saturation: the common factor s ∈ (0, 1]; 1 = nothing saturated.
        utilisation: |u_i|/ℓ_i, N values in [0, 1].
        unavailable: indices of the actuators left out.
        rank: rank of the available axes (0 when none is available).
        reason: why nothing was commanded (no actuator available, non-finite request), or None.
    """

    commands: Array
    requested: Array
    delivered: Array
    unallocated: Array
    unreachable: Array
    saturation: float
    utilisation: Array
    unavailable: tuple[int, ...]
    rank: int
    reason: str | None = None

    @property
    def saturated(self) -> bool:
        """Whether the common factor scaled the commands down."""
        return self.saturation < 1.0


@dataclass(frozen=True)
class _Solver:
    """The precomputed pieces for one availability mask."""

    columns: NDArray[np.intp]  # indices of the available actuators
    pseudo_inverse: Array      # A_a⁺, shape (n_a, 3)
    basis: Array               # Q, orthonormal basis of range(A_a), shape (3, rank)
    rank: int
    unavailable: tuple[int, ...]


@dataclass
class Allocator:
    """Minimum-norm allocation of a body torque to an :class:`ActuatorSet`.

    The pseudo-inverse of each availability mask is computed once, on first use, and kept
    (``solver_cache``): the per-sample cost is one (N × 3)·(3) product and the scaling.

    Args:
        actuators: axes and limits (the allocator's model of the hardware).
        rank_tolerance: singular values below this fraction of the largest are treated as 0.
    """

    actuators: ActuatorSet
    rank_tolerance: float = RANK_TOLERANCE
    solver_cache: dict[tuple[bool, ...], _Solver] = field(default_factory=dict, repr=False)

    def solver(self, available: ArrayLike | None = None) -> _Solver:
        """Pseudo-inverse, range basis and rank of the available columns (cached per mask)."""
        mask = as_availability(available, self.actuators.count)
        cached = self.solver_cache.get(mask)
        if cached is None:
            columns = np.flatnonzero(mask)
            unavailable = tuple(i for i, up in enumerate(mask) if not up)
            matrix = self.actuators.axes[:, columns]
            if columns.size == 0:
                cached = _Solver(columns, np.zeros((0, 3)), np.zeros((3, 0)), 0, unavailable)
            else:
                left, values, right = np.linalg.svd(matrix, full_matrices=False)
                rank = int(np.count_nonzero(values > self.rank_tolerance * values[0]))
                pinv = (right[:rank].T / values[:rank]) @ left[:, :rank].T
                cached = _Solver(columns, _read_only(pinv), _read_only(left[:, :rank].copy()),
                                 rank, unavailable)
            self.solver_cache[mask] = cached
        return cached

    def allocate(self, torque: ArrayLike, available: ArrayLike | None = None, *,
                 omega: ArrayLike | None = None) -> Allocation:
        """Commands u for the body torque τ (N·m), delivered torque A u and the bookkeeping.

        Args:
            torque: the requested τ, N·m, body frame (the MSM torque, eq. tau.servo.L).
            available: N booleans (None = all); False drops an actuator, the others take
                over on this very call.
            omega: body rate ω, rad/s; when given, a rank-deficient set delivers the
                projection onto the workless reachable torques (range ∩ ω^⊥) instead of the
                orthogonal projection onto the range (docs/actuation.md). Behind the
                energy-conserving hold (:mod:`msm_ros.law.sampled_data`), whose torque is
                ⊥ the hold integral W rather than ω, pass W here.

        All actuators unavailable or a non-finite τ or ω give zero commands and a
        ``reason``, not an exception: at run time the caller counts it.
        """
        solver = self.solver(available)
        count = self.actuators.count
        requested = np.array(torque, dtype=float).reshape(-1)
        if requested.shape != (3,):
            raise ConfigError(f'torque needs 3 numbers, got shape {np.shape(torque)}')
        unavailable = solver.unavailable
        rate = None if omega is None else np.array(omega, dtype=float).reshape(-1)
        reason = None
        if not np.all(np.isfinite(requested)):
            reason = f'non-finite torque request {requested.tolist()}'
        elif rate is not None and (rate.shape != (3,) or not np.all(np.isfinite(rate))):
            reason = f'non-finite or malformed omega {rate.tolist()}'
        elif solver.rank == 0:
            reason = 'no actuator available'
        if reason is not None:
            zeros = np.zeros(count)
            return Allocation(zeros, requested, np.zeros(3), requested.copy(), requested.copy(),
                              1.0, zeros.copy(), unavailable, solver.rank, reason)
        target = requested
        if rate is not None and solver.rank < 3:
            target = self._workless(requested, solver.basis, rate)
        # a finite request so large that A⁺τ could overflow is allocated as τ/|τ|∞ (the
        # saturation factor then includes 1/|τ|∞): the commands stay finite, within limits
        peak = float(np.max(np.abs(target)))
        size = peak if peak > _HUGE else 1.0
        unit = target / size if size != 1.0 else target
        local = solver.pseudo_inverse @ unit
        reach = self.actuators.axes[:, solver.columns] @ local
        limits = self.actuators.limits[solver.columns]
        scale = common_scale(local, limits)
        commands = np.zeros(count)
        commands[solver.columns] = local * scale
        if scale < 1.0:  # round-off of 1/peak must not leave |u_i| a hair above ℓ_i
            commands = np.clip(commands, -self.actuators.limits, self.actuators.limits)
        delivered = reach * scale
        return Allocation(commands, requested, delivered, requested - delivered,
                          requested - reach * size, scale / size,
                          np.abs(commands) / self.actuators.limits, unavailable, solver.rank)

    @staticmethod
    def _workless(torque: Array, basis: Array, omega: Array) -> Array:
        """Projection of τ onto range(Q) ∩ ω^⊥: Q(c − (c·w)w/|w|²), c = Qᵀτ, w = Qᵀω."""
        coords: Array = basis.T @ torque
        along: Array = basis.T @ omega
        size = float(along @ along)
        if size > 1e-12 * float(omega @ omega):  # else |w| ≤ 1e-6 |ω|: ω ⊥ range, all workless
            coords = coords - (float(coords @ along) / size) * along
        delivered: Array = basis @ coords
        return delivered


def axes_of(vectors: Sequence[Sequence[float]]) -> Array:
    """A (3 × N) from N axis vectors given one per actuator (the transpose of a list of rows)."""
    axes: Array = np.asarray(vectors, dtype=float).T
    return axes


@dataclass(frozen=True)
class ActuatorConfig:
    """The checked parameters: joint names, the actuator set and the availability mask."""

    joints: tuple[str, ...]
    actuators: ActuatorSet
    available: tuple[bool, ...]
    frame_id: str


def actuator_config(values: Mapping[str, Any]) -> ActuatorConfig:
    """The :class:`ActuatorConfig` of parsed allocator parameters.

    Raises:
        ConfigError: ``actuator_axes``, ``actuator_limits`` or ``available`` do not have
            one entry per joint (the message names the counts and the values).
    """
    joints = tuple(values['joints'])
    limits = list(values['actuator_limits'])
    axes = list(values['actuator_axes'])
    if len(axes) != 3 * len(joints):
        raise ConfigError(f'actuator_axes needs 3 × {len(joints)} numbers (row major: the x '
                          f'row, the y row, the z row) for joints {list(joints)}, '
                          f'got {len(axes)}: {axes}')
    actuators = ActuatorSet.from_values(axes, limits[0] if len(limits) == 1 else limits)
    available = as_availability(values['available'] or None, len(joints))
    return ActuatorConfig(joints, actuators, available, values['body_frame_id'])
