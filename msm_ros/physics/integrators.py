# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Gauss–Legendre collocation, the implicit Runge–Kutta family that keeps quadratic invariants.

Every s-stage Gauss–Legendre method (order 2s) conserves each quadratic first integral
exactly, so the rigid body's H = ½L·σ⁻¹L (eq. H.rigidbody.L) is kept to round-off with no
projection step; scipy has no such method, and its solvers stay the reference in the tests.
:meth:`GaussLegendre.step` (numpy, simplified Newton) solves any field; for Euler's equations
under a held torque :meth:`GaussLegendre.step_floats` (one body) and
:meth:`GaussLegendre.step_batch` (B bodies) run the fixed point of the compiled kernels
(:mod:`msm_ros.physics.kernels`), to the same round-off. Why and how: docs/physics.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.errors import IntegrationError
from msm_ros.jit import PARALLEL_LOCK
from msm_ros.physics import kernels
from msm_ros.physics.rigid_body import invert, matmul, rational_solve
from msm_ros.typing import Array, Vector3

__all__ = ['VectorField', 'HeldField', 'BatchField', 'GaussLegendre', 'Step', 'FloatStep',
           'BatchStep']


class VectorField(Protocol):
    """An autonomous ODE y' = f(y) with y of shape (n,); f must also accept stacks (s, n).

    The state is positional-only, so implementations name it as they like (``momentum``).
    """

    def __call__(self, y: Array, /) -> Array:
        """f(y)."""

    def jacobian(self, y: Array, /) -> Array:
        """∂f/∂y at y."""


class HeldField(VectorField, Protocol):
    """Euler's equations with a held torque, as the compiled kernels take them."""

    @property
    def kernel_arrays(self) -> tuple[Array, Array]:
        """(σ⁻¹, τ): (3, 3) and (3,) for one body, (B, 3, 3) and (B, 3) for a batch."""


class BatchField(HeldField, Protocol):
    """A :class:`HeldField` of B bodies that also gives one row's field (Newton's)."""

    def body(self, index: int, /) -> VectorField:
        """Row ``index``'s field alone."""


@dataclass(frozen=True)
class Step:
    """One accepted step: the new state and the stage values Y_i at t + c_i h."""

    y: Array
    stages: Array
    stage_derivatives: Array


class BatchStep(NamedTuple):
    """:class:`Step` of B rows: y (B, 3), the stage values Y_i and f(Y_i), (B, s, 3)."""

    y: Array
    stages: Array
    stage_derivatives: Array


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


@cache
def _quadrature(stages: int) -> tuple[Array, Array]:
    """Gauss–Legendre nodes and weights on (0, 1), read-only: shared by every method of s stages."""
    points, weights = np.polynomial.legendre.leggauss(stages)
    nodes, weights = (points + 1.0) / 2.0, weights / 2.0
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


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

    @property
    def nodes(self) -> Array:
        """Collocation nodes c_i in (0, 1)."""
        return _quadrature(self.stages)[0]

    @property
    def weights(self) -> Array:
        """Quadrature weights b_i (sum 1)."""
        return _quadrature(self.stages)[1]

    @cached_property
    def matrix(self) -> Array:
        """Butcher matrix A: A_ij = ∫₀^{c_i} ℓ_j, from Σ_j A_ij c_j^(k−1) = c_i^k / k."""
        powers = np.arange(1, self.stages + 1)
        vandermonde = self.nodes[:, None] ** (powers - 1)
        rhs = self.nodes[:, None] ** powers / powers
        matrix: Array = rational_solve(vandermonde.T, rhs.T).T  # not LAPACK: any CPU's bits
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
        extrapolation: Array = rational_solve(vandermonde.T, rhs.T).T
        return extrapolation

    @cached_property
    def tables(self) -> Array:
        """The Butcher matrix A with the weights b as its last row, (s + 1, s): the kernels'."""
        tables: Array = np.vstack([self.matrix, self.weights[None, :]])
        return tables

    def predict(self, derivatives: ArrayLike, h: float) -> list[Vector3]:
        """Stage increments for the step after the one with stage derivatives ``derivatives``."""
        z = np.empty((self.stages, 3))
        kernels.predict(self.extrapolation, np.asarray(derivatives, dtype=float), h, z)
        return [(a, b, c) for a, b, c in z.tolist()]

    def step_batch(self, f: BatchField, y: Array, h: float,
                   previous: Array | None = None) -> BatchStep:
        """:meth:`step_floats` of B bodies at once (:func:`msm_ros.physics.kernels.solve_batch`).

        y (B, 3); ``previous``: the last step's stage derivatives (B, s, 3), which predict the
        first guess (zero if None). Rows that stop contracting, or run out of iterations, are
        redone by :meth:`step` on ``f.body(row)``, which raises :class:`IntegrationError` if
        Newton fails too.
        """
        inverse, torque = f.kernel_arrays
        y = np.ascontiguousarray(y, dtype=float)
        count = y.shape[0]
        torque = np.ascontiguousarray(np.broadcast_to(torque, (count, 3)))
        out, solved = np.empty((count, 3)), np.empty(count, dtype=np.bool_)
        stages, derivatives = np.empty((count, self.stages, 3)), np.empty((count, self.stages, 3))
        with PARALLEL_LOCK:
            kernels.solve_batch(self.tables, self.extrapolation, inverse, torque, y, h,
                                derivatives if previous is None else previous,
                                previous is not None, self.tolerance, self.max_iterations, out,
                                stages, derivatives, solved)
        for row in np.flatnonzero(~solved):
            one = self.step(f.body(int(row)), y[row], h)
            out[row], stages[row], derivatives[row] = one.y, one.stages, one.stage_derivatives
        return BatchStep(out, stages, derivatives)

    def step_floats(self, f: HeldField, y: Vector3, h: float,
                    start: ArrayLike | None = None) -> FloatStep:
        """:meth:`step` of one body by the fixed point (:func:`msm_ros.physics.kernels.solve`).

        Args:
            f: the field: σ⁻¹ and the held τ.
            y: the state at the start of the step.
            h: the step.
            start: first guess of the stage increments Z_i (e.g. :meth:`predict`); zero if None.

        Stops when the remaining error of the stages is below ``tolerance`` times the state
        scale (the Banach bound θ/(1−θ)·Δ, or Δ itself, or Δ stalled within a few ulps);
        if the iteration stops contracting first (too stiff or too long a step for fixed
        point), the step is redone by :meth:`step` (simplified Newton), which raises if that
        fails too.
        """
        inverse, torque = f.kernel_arrays
        s = self.stages
        z = np.zeros((s, 3)) if start is None else np.array(start, dtype=float)
        out, stages, derivatives = np.empty(3), np.empty((s, 3)), np.empty((s, 3))
        state = np.array(y, dtype=float)
        if not kernels.solve(self.tables, inverse, torque, state, h, z, self.tolerance,
                             self.max_iterations, out, stages, derivatives):
            return FloatStep.from_step(self.step(f, state, h))
        return FloatStep.from_step(Step(out, stages, derivatives))

    def step(self, f: VectorField, y: Array, h: float, start: ArrayLike | None = None) -> Step:
        """Advance y' = f(y) by h; raises :class:`IntegrationError` if Newton fails.

        ``start``: first guess of the stage increments Z_i, shape (s, n) (e.g. :meth:`predict`).
        """
        s, n = self.stages, y.shape[0]
        a = self.matrix
        # Simplified Newton: one inverse of I − h A⊗J(y) per step, reused in every iteration
        # (for these 6×6 or 9×9 systems an explicit inverse is cheaper than LU calls).
        newton = invert(np.eye(s * n) - h * (
            a[:, None, :, None] * f.jacobian(y)[None, :, None, :]).reshape(s * n, s * n))
        z = np.zeros((s, n)) if start is None else np.array(start, dtype=float)
        scale = self.tolerance * (np.max(np.abs(y)) + 1e-300)
        previous = math.inf
        for _ in range(self.max_iterations):
            derivatives = f(y + z)
            residual = z - h * matmul(a, derivatives)  # fixed sums: the same bits on any CPU
            delta = matmul(newton, -residual.reshape(-1, 1))[:, 0]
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
        return Step(y + h * matmul(self.weights[None], derivatives)[0], stages, derivatives)
