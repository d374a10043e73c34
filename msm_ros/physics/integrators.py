# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Gauss–Legendre collocation, the implicit Runge–Kutta family that keeps quadratic invariants.

Every s-stage Gauss–Legendre method (order 2s) conserves each quadratic first integral
exactly, so the rigid body's H = ½L·σ⁻¹L (eq. H.rigidbody.L) is kept to round-off with no
projection step; scipy has no such method, and its solvers stay the reference in the tests.
:meth:`GaussLegendre.step` (numpy, simplified Newton), :meth:`GaussLegendre.step_floats`
(fixed point on Python floats) and :meth:`GaussLegendre.step_batch` (the fixed point on B
rows) solve the same stage equations to the same round-off. Why and how: docs/physics.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple, Protocol, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.errors import IntegrationError
from msm_ros.typing import Array, Vector3

__all__ = ['VectorField', 'FloatField', 'BatchField', 'GaussLegendre', 'Step', 'FloatStep',
           'BatchStep']


#: A fixed-point correction that stops shrinking this close to the tolerance is round-off.
_STALL = 16.0


class VectorField(Protocol):
    """An autonomous ODE y' = f(y) with y of shape (n,); f must also accept stacks (s, n).

    The state is positional-only, so implementations name it as they like (``momentum``).
    """

    def __call__(self, y: Array, /) -> Array:
        """f(y)."""

    def jacobian(self, y: Array, /) -> Array:
        """∂f/∂y at y."""


class FloatField(VectorField, Protocol):
    """A :class:`VectorField` of 3-vectors that also evaluates f on 3 Python floats."""

    def evaluate(self, y: Vector3, /) -> Vector3:
        """f(y) on 3 Python floats."""


class BatchField(Protocol):
    """y' = f(y) of B independent systems: f on states (B, n), and one row's field."""

    def __call__(self, y: Array, /) -> Array:
        """Evaluate f on states (B, n)."""

    def body(self, index: int, /) -> VectorField:
        """Row ``index``'s field alone."""

    def rows(self, indices: NDArray[np.intp], /) -> BatchField:
        """The field of the rows ``indices``."""


def _batch_verdict(change: Array, previous: Array, rate: Array,
                   scale: Array) -> tuple[Array, NDArray[np.bool_], NDArray[np.bool_]]:
    """One fixed-point iteration of each row judged: (rate, done, diverging).

    The contraction rate θ so far; done when the Banach bound θ/(1−θ)·Δ or Δ itself is
    within ``scale`` (or, not contracting, stalled within a few ulps); diverging otherwise.
    """
    contracting = change < previous
    rate = np.where(contracting, np.maximum(rate, change / previous), rate)
    diverging = ~contracting & (change > _STALL * scale)
    done = np.where(contracting, (change <= scale) | (
        (rate > 0.0) & (rate * change <= (1.0 - rate) * scale)), ~diverging)
    return rate, done, diverging


def _combine(weights: Sequence[float], vectors: Sequence[Sequence[float]], h: float) -> Vector3:
    """H Σ_j w_j v_j of 3-vectors, unrolled: the inner loop of the float path."""
    a = b = c = 0.0
    # both s long; no strict=: a zip keyword costs ~0.1 µs per call on this hot path
    for w, (u, v, x) in zip(weights, vectors):  # noqa: B905
        a += w * u
        b += w * v
        c += w * x
    return h * a, h * b, h * c


def _combine_rows(weights: Sequence[float], vectors: Sequence[Array],
                  h: float | Array) -> Array:
    """H Σ_j w_j v_j of (B, n) arrays, in :func:`_combine`'s order (the same bits)."""
    total = weights[0] * vectors[0]
    for w, v in zip(weights[1:], vectors[1:]):  # noqa: B905 - both s long
        total = total + w * v
    combined: Array = h * total
    return combined


def _row_max_abs(values: Array) -> Array:
    """Return max_j |v_ij| per row of a (B, n) array.

    Column by column: exact, and far cheaper than a reduction over a short last axis.
    """
    size = np.abs(values)
    peak = size[:, 0]
    for j in range(1, size.shape[1]):
        peak = np.maximum(peak, size[:, j])
    return peak


def _float_rows(matrix: Array) -> tuple[tuple[float, ...], ...]:
    """A 2-D array as nested tuples of Python floats."""
    return tuple(tuple(map(float, row)) for row in matrix)


@dataclass(frozen=True)
class Step:
    """One accepted step: the new state and the stage values Y_i at t + c_i h."""

    y: Array
    stages: Array
    stage_derivatives: Array


class BatchStep(NamedTuple):
    """:class:`Step` of B rows: y (B, n), and per stage i the values Y_i and f(Y_i), (B, n)."""

    y: Array
    stages: tuple[Array, ...]
    stage_derivatives: tuple[Array, ...]


class FloatStep(NamedTuple):
    """:class:`Step` on tuples of floats: y, the stage values Y_i and f(Y_i)."""

    y: Vector3
    stages: tuple[Vector3, ...]
    stage_derivatives: tuple[Vector3, ...]

    @classmethod
    def from_step(cls, step: Step) -> FloatStep:
        """``step`` of a 3-vector system as floats."""
        return cls(tuple(step.y.tolist()), tuple(map(tuple, step.stages.tolist())),
                   tuple(map(tuple, step.stage_derivatives.tolist())))


@dataclass(frozen=True)
class GaussLegendre:
    """The s-stage Gauss–Legendre method (order 2s), stage equations solved by Newton.

    Args:
        stages: s ≥ 1.
        tolerance: stop Newton when the correction is below ``tolerance`` times the state
            scale; the default reaches round-off, which quadratic invariants need.
        max_iterations: Newton iterations before :class:`IntegrationError`.
    """

    stages: int = 2
    tolerance: float = 1e-15
    max_iterations: int = 50

    def __post_init__(self) -> None:
        if self.stages < 1:
            raise ValueError(f'stages must be >= 1, got {self.stages}')

    @property
    def order(self) -> int:
        """The method's order, 2s."""
        return 2 * self.stages

    @cached_property
    def nodes(self) -> Array:
        """Collocation nodes c_i in (0, 1)."""
        return (np.polynomial.legendre.leggauss(self.stages)[0] + 1.0) / 2.0

    @cached_property
    def weights(self) -> Array:
        """Quadrature weights b_i (sum 1)."""
        return np.polynomial.legendre.leggauss(self.stages)[1] / 2.0

    @cached_property
    def matrix(self) -> Array:
        """Butcher matrix A: A_ij = ∫₀^{c_i} ℓ_j, from Σ_j A_ij c_j^(k−1) = c_i^k / k."""
        powers = np.arange(1, self.stages + 1)
        vandermonde = self.nodes[:, None] ** (powers - 1)
        rhs = self.nodes[:, None] ** powers / powers
        matrix: Array = np.linalg.solve(vandermonde.T, rhs.T).T
        return matrix

    @cached_property
    def extrapolation(self) -> Array:
        """E with E_ij = ∫₁^{1+c_i} ℓ_j, the predictor of the next step's stages.

        The next step's stage increments Z_i ≈ h Σ_j E_ij F_j from this step's stage derivatives F_j
        (its collocation polynomial continued).
        """
        powers = np.arange(1, self.stages + 1)
        vandermonde = self.nodes[:, None] ** (powers - 1)
        rhs = ((1.0 + self.nodes[:, None]) ** powers - 1.0) / powers
        extrapolation: Array = np.linalg.solve(vandermonde.T, rhs.T).T
        return extrapolation

    @cached_property
    def _float_tables(self) -> tuple[tuple[tuple[float, ...], ...], tuple[float, ...],
                                     tuple[tuple[float, ...], ...]]:
        return (_float_rows(self.matrix), tuple(map(float, self.weights)),
                _float_rows(self.extrapolation))

    def predict(self, derivatives: Sequence[Vector3], h: float) -> list[Vector3]:
        """Stage increments for the step after the one with stage derivatives ``derivatives``."""
        return [_combine(row, derivatives, h) for row in self._float_tables[2]]

    def predict_batch(self, derivatives: Sequence[Array], h: float | Array) -> list[Array]:
        """:meth:`predict` of a batch: stage derivatives (B, n) each, h a float or (B,)."""
        h = h if np.ndim(h) == 0 else np.asarray(h, dtype=float)[:, None]
        return [_combine_rows(row, derivatives, h) for row in self._float_tables[2]]

    def step_batch(self, f: BatchField, y: Array, h: float | Array,
                   start: Sequence[Array] | None = None) -> BatchStep:
        """:meth:`step_floats` on B rows at once: y (B, n), h a float or one per row (B,).

        Each row iterates until its own bound holds (as :meth:`step_floats` decides it) and
        keeps the stages of that iteration; rows that stop contracting, or run out of
        iterations, are redone by :meth:`step` on ``f.body(row)``, which raises
        :class:`IntegrationError` if Newton fails too. ``start``: per stage the first guess
        of the increments Z_i, (B, n) each (e.g. :meth:`predict_batch`); zero if None.
        """
        matrix, weights, _ = self._float_tables
        y = np.asarray(y, dtype=float)
        steps = h if np.ndim(h) == 0 else np.asarray(h, dtype=float)[:, None]
        zero = np.zeros_like(y)
        solved = [zero.copy() for _ in range(self.stages)]
        # the work set: rows still iterating, compacted once half of them stopped
        rows = np.arange(y.shape[0])
        field, values, step = f, y, steps
        z = [zero] * self.stages if start is None else list(start)
        scale = self.tolerance * (_row_max_abs(y) + 1e-300)
        previous = np.full(y.shape[0], math.inf)
        rate = np.zeros(y.shape[0])
        live = np.ones(y.shape[0], dtype=bool)
        failed: list[NDArray[np.intp]] = []
        with np.errstate(divide='ignore', invalid='ignore'):  # change / previous of 0 / 0
            for _ in range(self.max_iterations):
                derivatives = [field(values + zi) for zi in z]
                new = [_combine_rows(row, derivatives, step) for row in matrix]
                change = _row_max_abs(new[0] - z[0])
                for a, b in zip(new[1:], z[1:]):  # noqa: B905 - both s long
                    change = np.maximum(change, _row_max_abs(a - b))
                rate, done, diverging = _batch_verdict(change, previous, rate, scale)
                finished = live & done
                if finished.any():
                    for kept, value in zip(solved, new):  # noqa: B905 - both s long
                        kept[rows[finished]] = value[finished]
                failed.append(rows[live & diverging])
                live &= ~done & ~diverging
                remaining = int(np.count_nonzero(live))
                if remaining == 0:
                    break
                z, previous = new, change
                if remaining <= len(rows) // 2:  # compact: the stopped rows cost nothing more
                    keep = np.flatnonzero(live)
                    rows, values, scale, rate = rows[keep], values[keep], scale[keep], rate[keep]
                    z, previous = [zi[keep] for zi in z], previous[keep]
                    step = step if np.ndim(step) == 0 else cast('Array', step)[keep]
                    field = f.rows(rows)
                    live = np.ones(len(rows), dtype=bool)
        failed.append(rows[live])
        stages = tuple([y + zi for zi in solved])
        final = tuple([f(stage) for stage in stages])
        result = y + _combine_rows(weights, final, steps)
        step_result = BatchStep(result, stages, final)
        self._redo_by_newton(f, y, h, np.concatenate(failed), step_result)
        return step_result

    def _redo_by_newton(self, f: BatchField, y: Array, h: float | Array,
                        rows: NDArray[np.intp], into: BatchStep) -> None:
        """Redo ``rows`` of a batch step by :meth:`step` and write them ``into`` its arrays."""
        for row in rows:
            one = self.step(f.body(int(row)), y[row],
                            float(h if np.ndim(h) == 0 else np.asarray(h)[row]))
            into.y[row] = one.y
            for i in range(self.stages):
                into.stages[i][row] = one.stages[i]
                into.stage_derivatives[i][row] = one.stage_derivatives[i]

    def step_floats(self, f: FloatField, y: Vector3, h: float,
                    start: Sequence[Vector3] | None = None) -> FloatStep:
        """:meth:`step` for a 3-vector on floats: Z_i = h Σ_j a_ij f(y + Z_j) by fixed point.

        Args:
            f: the field, evaluated on 3 floats.
            y: the state at the start of the step.
            h: the step.
            start: first guess of the stage increments Z_i (e.g. :meth:`predict`); zero if None.

        Stops when the remaining error of the stages is below ``tolerance`` times the state
        scale: after a correction Δ at contraction rate θ (the largest ratio of successive
        corrections seen in this step) it is θ/(1−θ)·Δ (Banach), which saves the confirming
        iteration; or when Δ itself is below that bound, or stalls within a few ulps of it.
        If the iteration stops contracting before (too stiff or too long a step for fixed
        point), the step is redone by :meth:`step` (simplified Newton), which raises if that
        fails too.
        """
        matrix, weights, _ = self._float_tables
        evaluate = f.evaluate
        y1, y2, y3 = y
        z = [(0.0, 0.0, 0.0)] * self.stages if start is None else start
        scale = self.tolerance * (max(abs(y1), abs(y2), abs(y3)) + 1e-300)
        previous, rate = math.inf, 0.0
        for _ in range(self.max_iterations):
            derivatives = [evaluate((y1 + a, y2 + b, y3 + c)) for a, b, c in z]
            new = [_combine(row, derivatives, h) for row in matrix]
            change = max([max(abs(a - p), abs(b - q), abs(c - r))
                          for (a, b, c), (p, q, r) in zip(new, z)])  # noqa: B905 - hot
            if change < previous:
                rate = max(rate, change / previous)  # 0 after the first iteration: unknown
                done = change <= scale or (rate > 0.0 and rate * change <= (1.0 - rate) * scale)
            elif change > _STALL * scale:
                break  # not contracting: hand over to Newton
            else:
                done = True  # stalled within a few ulps of the tolerance: round-off
            if done:
                # converged; as in step(), y is advanced with f at the final stages (any
                # leftover in the stage equations would drift H by ~h·|∇H|·change per step)
                stages = tuple([(y1 + a, y2 + b, y3 + c) for a, b, c in new])
                final = tuple([evaluate(stage) for stage in stages])
                a, b, c = _combine(weights, final, h)
                return FloatStep((y1 + a, y2 + b, y3 + c), stages, final)
            z, previous = new, change
        return FloatStep.from_step(self.step(f, np.array(y, dtype=float), h))

    def step(self, f: VectorField, y: Array, h: float, start: ArrayLike | None = None) -> Step:
        """Advance y' = f(y) by h; raises :class:`IntegrationError` if Newton fails.

        ``start``: first guess of the stage increments Z_i, shape (s, n) (e.g. :meth:`predict`).
        """
        s, n = self.stages, y.shape[0]
        a = self.matrix
        # Simplified Newton: one inverse of I − h A⊗J(y) per step, reused in every iteration
        # (for these 6×6 or 9×9 systems an explicit inverse is cheaper than LU calls).
        newton = np.linalg.inv(np.eye(s * n) - h * (
            a[:, None, :, None] * f.jacobian(y)[None, :, None, :]).reshape(s * n, s * n))
        z = np.zeros((s, n)) if start is None else np.array(start, dtype=float)
        scale = self.tolerance * (np.max(np.abs(y)) + 1e-300)
        previous = math.inf
        for _ in range(self.max_iterations):
            derivatives = f(y + z)
            residual = z - h * (a @ derivatives)
            delta = newton @ -residual.ravel()
            z += delta.reshape(s, n)
            change = float(np.max(np.abs(delta)))
            # linear convergence at rate θ leaves θ/(1−θ)·change in z (Hairer & Wanner IV.8);
            # trusting that estimate to a tenth of the tolerance saves the confirming iteration
            rate = change / previous  # 0 on the first iteration: no estimate yet
            if change <= scale or (0.0 < rate < 1.0
                                   and rate / (1.0 - rate) * change <= 0.1 * scale):
                break
            previous = change
        else:
            raise IntegrationError(
                f'Gauss–Legendre stages did not converge in {self.max_iterations} Newton '
                f'iterations at h = {h} s (last correction {np.max(np.abs(delta)):.3e}); '
                'reduce the step')
        stages = y + z
        derivatives = f(stages)
        return Step(y + h * (self.weights @ derivatives), stages, derivatives)
