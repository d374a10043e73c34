# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The free rigid body of the paper, in the body frame (SI units).

σ is the inertia tensor (kg·m²) in body-fixed axes, L the body angular momentum (N·m·s),
ω = σ⁻¹L the body angular velocity (rad/s, eq. omegaL), H = ½ L·σ⁻¹L the kinetic
energy (J, eq. H.rigidbody.L); Euler's equations with an applied body torque τ (N·m) read
dL/dt = L × ω + τ (eq. MPdotL without its metriplectic term). Functions take one vector
(3,) or a stack (..., 3); :meth:`InertiaTensor.principal` holds B bodies at once. Axes are
indexed ascending in code and named L(1), L(2), L(3) for users (eq.
rigidbody.CMS.equilibrium). Axis names and batches: docs/physics.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msm_ros.errors import InertiaError
from msm_ros.typing import Array

__all__ = ['InertiaTensor', 'PrincipalAxis', 'axis_label', 'as_vector3', 'cross', 'cross_matrix',
           'invert', 'matmul', 'matvec', 'rational_solve', 'row_dot']


#: Relative asymmetry of σ accepted as round-off.
_SYMMETRY_RTOL = 1e-9
#: Relative difference below which two principal moments count as equal (axis roles).
_EQUAL_MOMENTS_RTOL = 1e-9


def as_vector3(values: ArrayLike, name: str) -> Array:
    """Return *values* as a finite float vector of shape (3,), or raise ValueError naming it."""
    vec = np.asarray(values, dtype=float)
    if vec.shape != (3,):
        raise ValueError(f'{name} needs 3 numbers, got shape {vec.shape}')
    if not np.all(np.isfinite(vec)):
        raise ValueError(f'{name} must be finite, got {vec.tolist()}')
    return vec


_NEXT, _PREV = [1, 2, 0], [2, 0, 1]
#: Rows from which :func:`cross` works by columns.
_COLUMNS_FROM = 64


def row_dot(a: Array, b: Array) -> Array:
    """Return a·b over the last axis, kept as an axis of 1.

    A batch (B, 3) by columns: the same sum, in the same order, without a reduction over a
    short axis.
    """
    if a.ndim == 2 and b.ndim == 2 and a.shape[0] > 64:
        columns: Array = (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2])[:, None]
        return columns
    dot: Array = (a * b).sum(axis=-1, keepdims=True)
    return dot


def cross(a: Array, b: Array) -> Array:
    """A × b over the last axis; twice as fast as ``np.cross`` on the small stacks used here.

    A batch (more than :data:`_COLUMNS_FROM` rows of shape (B, 3)) is computed column by
    column (the same products, without the gathers that dominate on large arrays).
    """
    if a.ndim == 2 and b.ndim == 2 and a.shape[0] > _COLUMNS_FROM:
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))
        a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
        b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
        np.subtract(a1 * b2, a2 * b1, out=out[:, 0])
        np.subtract(a2 * b0, a0 * b2, out=out[:, 1])
        np.subtract(a0 * b1, a1 * b0, out=out[:, 2])
        return out
    product: Array = a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]
    return product


def matvec(matrix: ArrayLike, vectors: ArrayLike) -> Array:
    """M v of one or B vectors (..., 3), M (3, 3) or (B, 3, 3): rows summed left to right.

    (M₀₀v₀ + M₀₁v₁) + M₀₂v₂, as :func:`_matvec_floats` and the kernels sum it. numpy's
    matmul would hand it to BLAS, whose kernel (picked per CPU) sets the rounding: this
    order gives the same bits on every machine.
    """
    m, v = np.asarray(matrix, dtype=float), np.asarray(vectors, dtype=float)
    product: Array = (m[..., :, 0] * v[..., 0, None] + m[..., :, 1] * v[..., 1, None]
                      + m[..., :, 2] * v[..., 2, None])
    return product


def matmul(a: ArrayLike, b: ArrayLike) -> Array:
    """The product of 2-D arrays (n, k) @ (k, m), each sum over k taken left to right.

    The Newton steps' products: numpy's matmul would hand them to BLAS (docs/physics.md,
    The same bits on every CPU).
    """
    left, right = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    product: Array = left[:, :1] * right[:1]
    for k in range(1, left.shape[1]):
        product = product + left[:, k:k + 1] * right[k:k + 1]
    return product


def rational_solve(a: ArrayLike, b: ArrayLike) -> Array:
    """Solve a x = b, (n, n) · (n, m), exactly in rationals, then round once: any CPU's bits.

    For the constants that fix a run's bits (σ⁻¹, the Butcher tables), where LAPACK's
    rounding would follow the CPU's BLAS kernel; n is small (3, s).
    """
    rows = [[Fraction(x) for x in row] for row in np.hstack([a, b]).tolist()]
    n = len(rows)
    for column in range(n):
        pivot = next((r for r in range(column, n) if rows[r][column]), None)
        if pivot is None:
            raise np.linalg.LinAlgError('singular matrix')
        rows[column], rows[pivot] = rows[pivot], rows[column]
        head = rows[column]
        for r in range(n):
            if r != column and rows[r][column]:
                factor = rows[r][column] / head[column]
                rows[r] = [x - factor * y for x, y in zip(rows[r], head, strict=True)]
    return np.array([[float(x / row[i]) for x in row[n:]] for i, row in enumerate(rows)])


def invert(matrix: ArrayLike) -> Array:
    """M⁻¹ of a small square M by Gauss–Jordan with partial pivoting, in a fixed order.

    The Newton matrices (6×6, 9×9, …, each step): float, fast, and the same bits on every
    CPU, where ``np.linalg.inv`` follows the BLAS kernel.
    """
    m = np.array(matrix, dtype=float)
    n = m.shape[0]
    work = np.hstack([m, np.eye(n)])
    for column in range(n):
        pivot = column + int(np.argmax(np.abs(work[column:, column])))
        if work[pivot, column] == 0.0:
            raise np.linalg.LinAlgError('singular matrix')
        work[[column, pivot]] = work[[pivot, column]]
        work[column] = work[column] / work[column, column]
        factors = work[:, column].copy()
        factors[column] = 0.0
        work -= factors[:, None] * work[column]
    result: Array = work[:, n:]
    return result


def _matvec_floats(m: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """M v for a symmetric 3×3 M given row-major as 9 floats (v·M = M v), on Python floats."""
    a, b, c, d, e, f, g, h, i = m
    x, y, z = v
    return a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + i * z


def axis_label(name: str, role: str, moment: float) -> str:
    """What users read for a principal axis, e.g. ``L(1) (major, I = 10 kg·m²)``."""
    return f'{name} ({role}, I = {moment:g} kg·m²)'


@dataclass(frozen=True)
class PrincipalAxis:
    """A principal axis as the paper names it (docs/physics.md, axis names).

    Attributes:
        index: position in ``InertiaTensor.principal_moments`` (ascending): code only.
        name: ``'L(1)'`` (major), ``'L(2)'`` or ``'L(3)'`` (minor).
        role: ``'major'``, ``'intermediate'``, ``'minor'`` or, all moments equal, ``'isotropic'``.
        moment: the principal moment, kg·m².
    """

    index: int
    name: str
    role: str
    moment: float

    @property
    def key(self) -> str:
        """The name without parentheses, for column names: ``'L1'``."""
        return f'L{3 - self.index}'

    @property
    def label(self) -> str:
        """E.g. ``L(1) (major, I = 10 kg·m²)``."""
        return axis_label(self.name, self.role, self.moment)


def cross_matrix(v: Array) -> Array:
    """The matrix [v]× with [v]× u = v × u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class InertiaTensor:
    """A validated inertia tensor σ (kg·m²) in the body frame, with its principal axes.

    Attributes:
        matrix: σ, symmetric positive definite, shape (3, 3).
        inverse: σ⁻¹, shape (3, 3).
        principal_moments: eigenvalues of σ in ascending order, shape (3,).
        principal_axes: unit eigenvectors as columns, matching ``principal_moments``.
    """

    matrix: Array
    inverse: Array
    principal_moments: Array
    principal_axes: Array
    #: σ⁻¹'s diagonal, shape (B, 3), for a batch of diagonal tensors (:meth:`principal`);
    #: None for one body's tensor.
    diagonal_inverse: Array | None = None

    @classmethod
    def principal(cls, moments: ArrayLike) -> InertiaTensor:
        """The diagonal tensors of B bodies from their principal moments (B, 3), kg·m².

        Row b is body b's σ = diag(I_b) in its body frame (any order of the moments);
        ``matrix`` and ``inverse`` are (B, 3, 3), ``principal_moments`` (B, 3) ascending,
        ``principal_axes`` (B, 3, 3) (columns as for one body).

        Raises:
            InertiaError: not of shape (B, 3), or a moment that is not finite and > 0.
        """
        values = np.array(moments, dtype=float)
        if values.ndim != 2 or values.shape[1] != 3:
            raise InertiaError(f'batch inertia needs principal moments of shape (B, 3), '
                               f'got shape {values.shape}')
        bad = ~(np.isfinite(values) & (values > 0.0))
        if np.any(bad):
            row = int(np.flatnonzero(bad.any(axis=1))[0])
            raise InertiaError('inertia must be finite principal moments > 0 kg·m², got '
                               f'{values[row].tolist()} (body {row})')
        inverse_diagonal = 1.0 / values
        order = np.argsort(values, axis=1, kind='stable')
        eye = np.eye(3)
        matrix = values[:, :, None] * eye
        inverse = inverse_diagonal[:, :, None] * eye
        sorted_moments = np.take_along_axis(values, order, axis=1)
        axes = np.transpose(eye[order], (0, 2, 1))  # column k = unit vector of axis order[k]
        for array in (values, matrix, inverse, sorted_moments, axes, inverse_diagonal):
            array.setflags(write=False)
        return cls(matrix, inverse, sorted_moments, axes, inverse_diagonal)

    @property
    def batch(self) -> int | None:
        """B for a batch of tensors (:meth:`principal`), None for one body."""
        return None if self.diagonal_inverse is None else self.diagonal_inverse.shape[0]

    def rows(self, index: NDArray[np.intp]) -> InertiaTensor:
        """The tensors of the bodies ``index`` of a batch (:meth:`principal`)."""
        if self.diagonal_inverse is None:
            raise ValueError('rows of one body\'s tensor: only a batch has rows')
        return InertiaTensor(self.matrix[index], self.inverse[index],
                             self.principal_moments[index], self.principal_axes[index],
                             self.diagonal_inverse[index])

    def body(self, index: int) -> InertiaTensor:
        """One body's tensor of a batch (itself for one body)."""
        if self.diagonal_inverse is None:
            return self
        return InertiaTensor.from_values(self.matrix[index])

    @classmethod
    def from_values(cls, values: ArrayLike | Sequence[float]) -> InertiaTensor:
        """Build σ from 3 principal moments or 9 numbers (row-major symmetric tensor).

        Raises:
            InertiaError: wrong count, a non-finite entry, an asymmetric or a
                non-positive-definite tensor; the message gives the offending values.
        """
        flat = np.asarray(values, dtype=float).ravel()
        if flat.size == 3:
            matrix = np.diag(flat)
        elif flat.size == 9:
            matrix = flat.reshape(3, 3)
        else:
            raise InertiaError(
                f'inertia needs 3 principal moments or 9 tensor entries, got {flat.size}')
        if not np.all(np.isfinite(matrix)):
            raise InertiaError(f'inertia must be finite, got {flat.tolist()}')
        scale = float(np.max(np.abs(matrix)))
        if not np.allclose(matrix, matrix.T, rtol=0.0, atol=_SYMMETRY_RTOL * max(scale, 1e-300)):
            raise InertiaError(f'inertia tensor must be symmetric, got {matrix.tolist()}')
        matrix = 0.5 * (matrix + matrix.T)
        moments, axes = np.linalg.eigh(matrix)
        if moments[0] <= 0.0:
            raise InertiaError(
                'inertia tensor must be positive definite (all principal moments > 0 kg·m²), '
                f'got principal moments {moments.tolist()}')
        matrix.setflags(write=False)
        exact = rational_solve(matrix, np.eye(3))  # symmetric, as the exact inverse is
        for array in (exact, moments, axes):
            array.setflags(write=False)
        return cls(matrix, exact, moments, axes)

    def angular_velocity(self, momentum: ArrayLike) -> Array:
        """ω = σ⁻¹L (eq. omegaL), rad/s."""
        if self.diagonal_inverse is not None:
            velocity: Array = np.asarray(momentum, dtype=float) * self.diagonal_inverse
            return velocity
        momentum = np.asarray(momentum, dtype=float)
        if momentum.shape == (3,):  # one vector: on floats, in the same order (≈ 4× faster)
            return np.array(_matvec_floats(self._inverse_floats, momentum.tolist()))
        return matvec(self.inverse, momentum)

    @cached_property
    def _inverse_floats(self) -> tuple[float, ...]:
        return tuple(self.inverse.ravel().tolist())

    @cached_property
    def _matrix_floats(self) -> tuple[float, ...]:
        return tuple(self.matrix.ravel().tolist())

    def angular_velocity_floats(self, momentum: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`angular_velocity` of one vector as 3 Python floats (the integrator fast path)."""
        return _matvec_floats(self._inverse_floats, momentum)

    def angular_momentum_floats(self, omega: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`angular_momentum` of one vector as 3 Python floats (the controller's path)."""
        return _matvec_floats(self._matrix_floats, omega)

    def angular_momentum(self, omega: ArrayLike) -> Array:
        """L = σω, N·m·s."""
        if self.diagonal_inverse is not None:
            momentum: Array = np.asarray(omega, dtype=float) * self.principal_moments_by_axis
            return momentum
        omega = np.asarray(omega, dtype=float)
        if omega.shape == (3,):
            return np.array(_matvec_floats(self._matrix_floats, omega.tolist()))
        return matvec(self.matrix, omega)

    @cached_property
    def principal_moments_by_axis(self) -> Array:
        """σ's diagonal in body-axis order, shape (3,) or (B, 3) (not sorted)."""
        diagonal: Array = np.diagonal(self.matrix, axis1=-2, axis2=-1)
        return diagonal

    def hamiltonian(self, momentum: ArrayLike) -> NDArray[np.float64] | float:
        """Kinetic energy H = ½ L·σ⁻¹L (eq. H.rigidbody.L), J."""
        momentum = np.asarray(momentum, dtype=float)
        energy: NDArray[np.float64] | float = 0.5 * np.einsum('...i,...i->...', momentum,
                                                               self.angular_velocity(momentum))
        return energy

    def euler_rhs(self, momentum: ArrayLike, torque: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
        """dL/dt = L × ω + τ: Euler's equations in the body frame with applied torque τ."""
        momentum = np.asarray(momentum, dtype=float)
        rate: Array = cross(momentum, self.angular_velocity(momentum)) + np.asarray(
            torque, dtype=float)
        return rate

    def euler_jacobian(self, momentum: Array) -> Array:
        """∂(L × σ⁻¹L)/∂L = −[ω]× + [L]× σ⁻¹, shape (3, 3)."""
        return -cross_matrix(matvec(self.inverse, momentum)) + matmul(cross_matrix(momentum),
                                                                      self.inverse)

    @property
    def physical_problem(self) -> str | None:
        """Why no mass distribution has these principal moments, or None if one can.

        A rigid body's moments obey the triangle inequality I_max ≤ I_mid + I_min (each
        moment is a sum of two of the three second moments of the mass); MuJoCo and
        Basilisk refuse a tensor that breaks it. The paper's σ = (10, 5, 1) does, so it is
        accepted and reported, not refused (docs/physics.md, "The model").
        """
        low, mid, high = (float(m) for m in self.principal_moments)
        if high <= (low + mid) * (1.0 + _EQUAL_MOMENTS_RTOL):
            return None
        return (f'principal moments ({high:g}, {mid:g}, {low:g}) kg·m² break the triangle '
                f'inequality I_max ≤ I_mid + I_min ({high:g} > {mid + low:g}): no rigid body '
                'has them (as the paper\'s σ = (10, 5, 1)); check the value if it came from '
                'CAD')

    def principal_axis(self, axis: int) -> PrincipalAxis:
        """The paper's name, role and moment of ``principal_moments[axis]`` (docs/physics.md)."""
        moments = self.principal_moments
        if not 0 <= axis <= 2:
            raise IndexError(f'principal axis index must be 0, 1 or 2, got {axis}')
        moment = float(moments[axis])
        tolerance = _EQUAL_MOMENTS_RTOL * float(moments[2])

        def equal(other: float) -> bool:
            return abs(moment - other) <= tolerance

        if equal(moments[0]) and equal(moments[2]):
            role = 'isotropic'
        elif equal(moments[2]):
            role = 'major'
        elif equal(moments[0]):
            role = 'minor'
        else:
            role = 'intermediate'
        return PrincipalAxis(axis, f'L({3 - axis})', role, moment)

    @property
    def paper_axes(self) -> tuple[PrincipalAxis, PrincipalAxis, PrincipalAxis]:
        """The principal axes in the paper's order L(1), L(2), L(3) (major first)."""
        return self.principal_axis(2), self.principal_axis(1), self.principal_axis(0)

    def by_paper_axis(self, values: ArrayLike) -> dict[str, float]:
        """Per-axis ``values`` (indexed like ``principal_moments``) keyed L(1), L(2), L(3)."""
        values = np.asarray(values, dtype=float)
        return {axis.name: float(values[axis.index]) for axis in self.paper_axes}

    def axis_angles(self, momentum: ArrayLike, axis: ArrayLike | None = None) -> Array:
        """Angle (rad, in [0, π/2]) between the line of L and each principal axis.

        For a batch, ``axis`` (index into the ascending moments, one per body (B,)) gives
        only that axis' angle per body, shape (B,).
        """
        momentum = np.asarray(momentum, dtype=float)
        norm = np.linalg.norm(momentum, axis=-1, keepdims=True)
        if axis is not None and self.diagonal_inverse is not None:
            rows = np.arange(momentum.shape[0])
            columns = self.principal_axes[rows, :, np.asarray(axis)]
            along = np.einsum('bi,bi->b', momentum, columns)[:, None]
        else:
            along = (momentum @ self.principal_axes if self.diagonal_inverse is None
                     else np.einsum('bi,bik->bk', momentum, self.principal_axes))
        cosines = np.abs(along) / np.where(norm > 0.0, norm, np.inf)
        angles: Array = np.arccos(np.clip(cosines, 0.0, 1.0))
        return angles if axis is None or self.diagonal_inverse is None else angles[:, 0]
