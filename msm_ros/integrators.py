"""Gauss–Legendre collocation, the implicit Runge–Kutta family that keeps quadratic invariants.

Every s-stage Gauss–Legendre method (order 2s; s = 1 is the implicit midpoint rule) is
symplectic and conserves each quadratic first integral exactly. For the metriplectic rigid
body both H = ½L·σ⁻¹L (conserved) and |L|² (the Casimir, moved only by the servo) are
quadratic, so the integrator keeps H to round-off with no projection step. scipy has no
such method, hence this module; its solvers remain the independent reference in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from msm_ros.errors import IntegrationError

__all__ = ['VectorField', 'GaussLegendre', 'Step']

Array = NDArray[np.float64]


class VectorField(Protocol):
    """An autonomous ODE y' = f(y) with y of shape (n,); f must also accept stacks (s, n)."""

    def __call__(self, y: Array) -> Array: ...

    def jacobian(self, y: Array) -> Array: ...


@dataclass(frozen=True)
class Step:
    """One accepted step: the new state and the stage values Y_i at t + c_i h."""

    y: Array
    stages: Array
    stage_derivatives: Array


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
        return np.linalg.solve(vandermonde.T, rhs.T).T

    def step(self, f: VectorField, y: Array, h: float) -> Step:
        """Advance y' = f(y) by h; raises :class:`IntegrationError` if Newton fails."""
        s, n = self.stages, y.shape[0]
        a = self.matrix
        # Simplified Newton: one inverse of I − h A⊗J(y) per step, reused in every iteration
        # (for these 6×6 or 9×9 systems an explicit inverse is cheaper than LU calls).
        newton = np.linalg.inv(np.eye(s * n) - h * (
            a[:, None, :, None] * f.jacobian(y)[None, :, None, :]).reshape(s * n, s * n))
        z = np.zeros((s, n))
        scale = self.tolerance * (np.max(np.abs(y)) + 1e-300)
        for _ in range(self.max_iterations):
            derivatives = f(y + z)
            residual = z - h * (a @ derivatives)
            delta = newton @ -residual.ravel()
            z += delta.reshape(s, n)
            if np.max(np.abs(delta)) <= scale:
                break
        else:
            raise IntegrationError(
                f'Gauss–Legendre stages did not converge in {self.max_iterations} Newton '
                f'iterations at h = {h} s (last correction {np.max(np.abs(delta)):.3e}); '
                'reduce the step')
        stages = y + z
        derivatives = f(stages)
        return Step(y + h * (self.weights @ derivatives), stages, derivatives)
