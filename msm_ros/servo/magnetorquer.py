# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Magnetorquers: the MSM torque made workless with τ = m × B, and B-dot for comparison.

Body frame throughout: ω rad/s, L = σω N·m·s, B tesla, dipole m A·m², torque N·m. The
workless magnetic part of τ_servo (eq. tau.servo.L) is its projection on n = B × ω,
τ_m = [τ·n/|n|²] n, delivered by m = B × τ_m/|B|²: it keeps H and moves the Casimir at
sin²ψ times the unconstrained rate. Held over a period it is projected on B × W instead
(W = ∫ω dt, :meth:`MagnetorquerLaw.held_command`). B-dot, m = −k dB/dt, dissipates H.
Derivation, convergence and measurements: docs/actuation.md#magnetorquers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.errors import ConfigError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import hold_integral
from msm_ros.physics.rigid_body import cross
from msm_ros.servo.allocation import common_scale
from msm_ros.typing import Array

__all__ = ['PARALLEL_TOLERANCE', 'DipoleCommand', 'workless_magnetic_torque', 'dipole_for',
           'dipole_torque', 'limit_dipole', 'casimir_rate_ratio', 'MagnetorquerLaw', 'BDot']


#: sin∠(B, ω) at or below which the line B × ω is taken as undefined (zero command). The
#: direction of B × ω has an error of about δ/sin∠ for a relative measurement error δ of B
#: and ω; set it to the magnetometer's and gyro's δ (1e-3 ≈ 25 nT in a 25 µT field).
PARALLEL_TOLERANCE = 1e-3


@dataclass(frozen=True)
class DipoleCommand:
    """One magnetorquer sample (body frame).

    Attributes:
        dipole: m, A·m², after the common dipole limit; zero with a ``reason``.
        torque: m × B, N·m, the torque the command produces in the field it was computed for.
        scale: the common limit factor s ∈ (0, 1] (1 = not limited).
        reason: why the command is zero (B ∥ ω, no field, non-finite input), or None.
    """

    dipole: Array
    torque: Array
    scale: float = 1.0
    reason: str | None = None

    @property
    def limited(self) -> bool:
        """Whether the dipole limit scaled m down."""
        return self.scale < 1.0


def _zero(reason: str | None) -> DipoleCommand:
    return DipoleCommand(np.zeros(3), np.zeros(3), 1.0, reason)


def _finite3(value: ArrayLike) -> tuple[float, float, float] | None:
    """Three finite Python floats, or None for anything else."""
    try:
        x, y, z = (float(v) for v in np.asarray(value, dtype=float).reshape(3))
    except (TypeError, ValueError):
        return None
    return (x, y, z) if math.isfinite(x + y + z) else None


def _cross(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _project(tau: Sequence[float], b: Sequence[float], w: Sequence[float],
             tolerance: float) -> tuple[tuple[float, float, float], str | None]:
    """τ_m on Python floats (the per-sample path of :func:`workless_magnetic_torque`)."""
    b_square, w_square = _dot(b, b), _dot(w, w)
    if b_square == 0.0:
        return (0.0, 0.0, 0.0), 'zero magnetic field'
    if w_square == 0.0:
        return (0.0, 0.0, 0.0), None
    line = _cross(b, w)
    square = _dot(line, line)
    if square <= tolerance * tolerance * b_square * w_square:
        sine = math.sqrt(square / (b_square * w_square))
        return (0.0, 0.0, 0.0), (f'field parallel to omega (sin angle {sine:.2e} '
                                 f'<= {tolerance:g})')
    k = _dot(tau, line) / square
    return (k * line[0], k * line[1], k * line[2]), None


def _dots(a: Array, b: Array) -> Array:
    """a·b row by row, (B, 3) → (B,), in :func:`_dot`'s order (the same bits)."""
    dots: Array = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]
    return dots


def _project_rows(tau: Array, b: Array, w: Array, tolerance: float) -> Array:
    """:func:`_project` of B rows (B, 3): τ_m, zero where :func:`_project` gives zero."""
    b_square, w_square = _dots(b, b), _dots(w, w)
    line = cross(b, w)
    square = _dots(line, line)
    defined = (b_square != 0.0) & (w_square != 0.0) & (
        square > tolerance * tolerance * b_square * w_square)
    with np.errstate(divide='ignore', invalid='ignore'):
        k = np.where(defined, _dots(tau, line) / square, 0.0)
    projected: Array = k[:, None] * line
    return projected


def workless_magnetic_torque(torque: ArrayLike, field: ArrayLike, omega: ArrayLike, *,
                             parallel_tolerance: float = PARALLEL_TOLERANCE
                             ) -> tuple[Array, str | None]:
    """τ_m = [τ·n/|n|²] n with n = B × ω: the part of τ a magnetorquer can make without work.

    Returns (τ_m N·m, reason): a zero τ_m with a reason for a non-finite input, a zero field
    or sin∠(B, ω) ≤ ``parallel_tolerance``; ω = 0 gives zero with no reason (nothing to do).
    """
    checked = []
    for name, value in (('torque', torque), ('field', field), ('omega', omega)):
        floats = _finite3(value)
        if floats is None:
            return np.zeros(3), f'non-finite or malformed {name} {value!r}'
        checked.append(floats)
    tau, b, w = checked
    projected, reason = _project(tau, b, w, parallel_tolerance)
    return np.array(projected), reason


def dipole_for(torque: ArrayLike, field: ArrayLike) -> Array:
    """M = B × τ / |B|², A·m², the smallest dipole with m × B = τ for τ ⊥ B (B in T, τ in N·m)."""
    b = np.asarray(field, dtype=float)
    return cross(b, np.asarray(torque, dtype=float)) / float(b @ b)


def dipole_torque(dipole: ArrayLike, field: ArrayLike) -> Array:
    """τ = m × B, N·m, of a dipole m (A·m²) in the field B (T)."""
    return cross(np.asarray(dipole, dtype=float), np.asarray(field, dtype=float))


def limit_dipole(dipole: Array, limit: float | ArrayLike) -> tuple[Array, float]:
    """Scale m by one factor so that every |m_i| ≤ limit_i.

    ``limit`` is A·m², one value or one per body axis (three rods along x, y, z; 0 = no
    limit). Returns (m, s); the direction is kept,
    so m × B stays on the workless line.
    """
    limits = np.broadcast_to(np.asarray(limit, dtype=float), (3,))
    if not np.any(limits):
        return dipole, 1.0
    limits = np.where(limits > 0.0, limits, np.inf)
    scale = common_scale(dipole, limits)
    return (dipole * scale if scale < 1.0 else dipole), scale


def _check_limit(limit: float | tuple[float, ...]) -> None:
    values = np.broadcast_to(np.asarray(limit, dtype=float), (3,))
    if not np.all(np.isfinite(values)) or np.any(values < 0.0):
        raise ConfigError(f'dipole_limit must be finite and >= 0 A·m² (0 = none), got {limit}')


def casimir_rate_ratio(momentum: ArrayLike, field: ArrayLike, omega: ArrayLike) -> float:
    """sin²ψ = L·τ_m / L·τ_servo: ψ is the angle between B and L projected ⊥ ω.

    NaN where it is undefined: at an equilibrium (L ∥ ω, both rates 0) or for B ∥ ω.
    """
    m, b, w = (np.asarray(v, dtype=float) for v in (momentum, field, omega))
    w_hat = w / math.sqrt(float(w @ w))
    l_perp, b_perp = m - (m @ w_hat) * w_hat, b - (b @ w_hat) * w_hat
    norms = math.sqrt(float(l_perp @ l_perp) * float(b_perp @ b_perp))
    if norms == 0.0:
        return math.nan
    sine = float(cross(b_perp, l_perp) @ w_hat) / norms  # both ⊥ ω: their cross is ∥ ω
    return min(sine * sine, 1.0)


@dataclass(frozen=True)
class MagnetorquerLaw:
    """The MSM through magnetorquers: τ_servo (eq. tau.servo.L) → workless τ_m → dipole m.

    Args:
        law: the MSM law (inertia σ, gain 2kC').
        dipole_limit: A·m², one value or one per body axis (0 = none), applied by a common
            factor (:func:`limit_dipole`).
        parallel_tolerance: see :data:`PARALLEL_TOLERANCE`.
    """

    law: MetriplecticLaw
    dipole_limit: float | tuple[float, float, float] = 0.0
    parallel_tolerance: float = PARALLEL_TOLERANCE

    def __post_init__(self) -> None:
        _check_limit(self.dipole_limit)
        if not 0.0 <= self.parallel_tolerance < 1.0:
            raise ConfigError('parallel_tolerance must lie in [0, 1), '
                              f'got {self.parallel_tolerance}')

    def command(self, omega: ArrayLike, field: ArrayLike) -> DipoleCommand:
        """The dipole for the measured ω (rad/s) and B (T), both in the body frame."""
        w, b = _finite3(omega), _finite3(field)
        if w is None or b is None:
            name, value = ('omega', omega) if w is None else ('field', field)
            return _zero(f'non-finite or malformed {name} {value!r}')
        return self._command(self.law.torque_floats(w), b, w)

    def _command(self, tau: Sequence[float], b: tuple[float, float, float],
                 line_of: Sequence[float]) -> DipoleCommand:
        """τ projected on B × ``line_of`` (ω, or the hold integral W), then m, limited."""
        projected, reason = _project(tau, b, line_of, self.parallel_tolerance)
        if reason is not None or projected == (0.0, 0.0, 0.0):
            return _zero(reason)
        b_square = _dot(b, b)
        dipole, scale = limit_dipole(np.array(_cross(b, projected), dtype=float) / b_square,
                                     self.dipole_limit)
        return DipoleCommand(dipole, np.array(_cross(dipole.tolist(), b), dtype=float), scale)

    def command_batch(self, omega: Array, field: Array, *,
                      dipole_limit: float | Array = 0.0) -> tuple[Array, Array]:
        """:meth:`command` of B bodies (a batch law): ω and B (B, 3) → (m, m × B), (B, 3).

        Rows :meth:`command` gives a zero command (B ∥ ω, zero field) are zero;
        ``dipole_limit`` (A·m² on every body axis, 0 = none) is one value or one per body
        (B,) and replaces the law's own.
        """
        return self._command_rows(self.law.torque(omega), field, omega, dipole_limit)

    def _command_rows(self, tau: Array, b: Array, line_of: Array,
                      dipole_limit: float | Array) -> tuple[Array, Array]:
        projected = _project_rows(tau, b, line_of, self.parallel_tolerance)
        with np.errstate(divide='ignore', invalid='ignore'):
            dipole = np.where((_dots(b, b) > 0.0)[:, None],
                              cross(b, projected) / _dots(b, b)[:, None], 0.0)
        limits = np.asarray(dipole_limit, dtype=float)
        if np.any(limits):
            bound = np.where(limits > 0.0, limits, np.inf)
            peak = np.max(np.abs(dipole), axis=1) / bound
            scaled = peak > 1.0
            dipole = np.where(scaled[:, None], dipole * (1.0 / np.where(scaled, peak, 1.0))[
                :, None], dipole)
        return dipole, cross(dipole, b)

    def held_command_batch(self, omega: Array, field: Array, *, period: float,
                           max_step: float, dipole_limit: float | Array = 0.0,
                           max_iterations: int = 20) -> tuple[Array, Array]:
        """:meth:`held_command` of B bodies, (B, 3) each.

        Each row substitutes until its own change is ≤ 1e-12 of its |m × B| (or its command is
        zero).
        """
        tau = self.law.torque(omega)
        dipole, torque = self._command_rows(tau, field, omega, dipole_limit)
        if period <= 0.0:
            return dipole, torque
        inertia = self.law.inertia
        momentum = inertia.angular_momentum(omega)
        scale = np.max(np.abs(torque), axis=1)
        active = scale > 0.0
        for _ in range(max_iterations):
            if not active.any():
                break
            window = hold_integral(momentum, torque, inertia, period, max_step)
            new_dipole, new_torque = self._command_rows(tau, field, window, dipole_limit)
            converged = (np.max(np.abs(new_torque - torque), axis=1) <= 1e-12 * scale) | ~np.any(
                new_torque, axis=1)
            dipole[active], torque[active] = new_dipole[active], new_torque[active]
            active &= ~converged
        return dipole, torque

    def held_command(self, omega: ArrayLike, field: ArrayLike, *, period: float,
                     max_step: float, max_iterations: int = 20) -> DipoleCommand:
        """The dipole whose torque m × B, held for ``period`` s, does no work: m × B ⊥ W.

        W = ∫ω dt over the hold (rad) is predicted from L = σω at the sample with the held
        torque itself (:func:`~msm_ros.law.sampled_data.hold_integral`, steps no
        longer than ``max_step`` s: the plant's dt for a round-off match); ω (rad/s) and
        B (T) in the body frame. Fixed point by substitution, from :meth:`command`.
        """
        command = self.command(omega, field)
        if command.reason is not None or not np.any(command.torque) or period <= 0.0:
            return command
        inertia = self.law.inertia
        momentum = inertia.angular_momentum(np.asarray(omega, dtype=float))
        tau = self.law.torque_floats(_finite3(omega) or (0.0, 0.0, 0.0))
        b = _finite3(field) or (0.0, 0.0, 0.0)
        scale = float(np.max(np.abs(command.torque)))
        for _ in range(max_iterations):
            window = hold_integral(momentum, command.torque, inertia, period, max_step)
            updated = self._command(tau, b, window.tolist())
            converged = float(np.max(np.abs(updated.torque - command.torque))) <= 1e-12 * scale
            command = updated
            if converged or updated.reason is not None:
                break
        return command


@dataclass
class BDot:
    """B-dot detumbling m = −k dB/dt, dB/dt = (B_k − B_{k−1})/(t_k − t_{k−1}) in the body frame.

    Args:
        gain: k, A·m²·s/T (> 0).
        dipole_limit: as for :class:`MagnetorquerLaw`.

    The first sample (or one with no elapsed time) has no derivative: zero command with a
    reason. State: the previous sample, so one instance per field stream.
    """

    gain: float
    dipole_limit: float | tuple[float, float, float] = 0.0
    previous: tuple[float, Array] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not 0.0 < self.gain < math.inf:
            raise ConfigError(f'bdot gain must be finite and > 0 A·m²·s/T, got {self.gain}')
        _check_limit(self.dipole_limit)

    def command(self, field: ArrayLike, time: float) -> DipoleCommand:
        """The dipole for the body-frame field B (T) sampled at ``time`` (s)."""
        b = np.asarray(field, dtype=float)
        if b.shape != (3,) or not np.all(np.isfinite(b)) or not math.isfinite(time):
            return _zero(f'non-finite or malformed field sample {b.tolist()} at {time}')
        previous, self.previous = self.previous, (time, b.copy())
        if previous is None or not time > previous[0]:
            return _zero('no field derivative yet')
        rate = (b - previous[1]) / (time - previous[0])
        dipole, scale = limit_dipole(-self.gain * rate, self.dipole_limit)
        torque = dipole_torque(dipole, b)
        if not (np.all(np.isfinite(dipole)) and np.all(np.isfinite(torque))):  # overflow
            return _zero(f'non-finite dipole or torque of the field derivative '
                         f'{rate.tolist()} T/s')
        return DipoleCommand(dipole, torque, scale)
