# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The Casimir C(L²) of the MSM as a registry of forms (pure; SI units, body frame).

Each form is written for G(L²) = 2kC(L²), G(0) = 0: the torque uses its derivative
G' = 2kC' (s, eq. tau.servo.L), the analysis reports G (s·(N·m·s)²) and the free energy
F = H + ζ_G·G (eq. free.energy.F.rigidbody). :data:`CASIMIRS` maps the controller
parameter ``casimir`` to its class; each class names the parameters it is built from.
Derivation, the sets a sign change of C' selects, worked examples: docs/physics.md §7.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from msm_ros.errors import ConfigError
from msm_ros.typing import Array

__all__ = ['Casimir', 'ConstantCasimir', 'PolynomialCasimir', 'TanhCasimir', 'FORMS',
           'SelectedSet', 'make_casimir', 'check_bounded', 'selected_sets',
           'free_energy_multiplier', 'casimir_parameters', 'CASIMIRS']


@runtime_checkable
class Casimir(Protocol):
    """G(L²) = 2kC(L²) of one form; arguments are |L|² in (N·m·s)²."""

    @property
    def form(self) -> str:
        """The form's name (a key of :data:`CASIMIRS`)."""
        ...

    def derivative(self, norm_sq: ArrayLike) -> Array:
        """G'(L²) = 2kC'(L²), s (the torque's gain)."""
        ...

    def derivative_float(self, norm_sq: float) -> float:
        """:meth:`derivative` of one float (the controller's per-sample path)."""
        ...

    def curvature(self, norm_sq: ArrayLike) -> Array:
        """G''(L²), s/(N·m·s)²."""
        ...

    def value(self, norm_sq: ArrayLike) -> Array:
        """G(L²) = 2kC(L²) with G(0) = 0, s·(N·m·s)²."""
        ...

    def bound(self, norm_sq_max: float) -> float:
        """An upper bound of |G'| on [0, norm_sq_max], s (inf if it overflows)."""
        ...

    def roots(self, low: float, high: float) -> list[float]:
        """The L² in (low, high) where G' changes sign, ascending."""
        ...

    @property
    def scale(self) -> float:
        """The form's gain scale s_G > 0, s (fixes ζ_G of the reported free energy)."""
        ...


@dataclass(frozen=True)
class ConstantCasimir:
    """G' = gain (s), G = gain·L²: the paper's numerical examples."""

    gain: float
    form: ClassVar[str] = 'constant'
    #: (controller parameter, attribute) pairs the form is built from.
    parameters: ClassVar[tuple[tuple[str, str], ...]] = (('gain', 'gain'),)

    def derivative(self, norm_sq: ArrayLike) -> Array:
        """G' = gain at every L²."""
        return np.full_like(np.asarray(norm_sq, dtype=float), self.gain)

    def derivative_float(self, norm_sq: float) -> float:
        """G' = gain."""
        del norm_sq  # the Protocol's argument; G' is constant
        return self.gain

    def curvature(self, norm_sq: ArrayLike) -> Array:
        """G'' = 0."""
        return np.zeros_like(np.asarray(norm_sq, dtype=float))

    def value(self, norm_sq: ArrayLike) -> Array:
        """G = gain·L²."""
        return self.gain * np.asarray(norm_sq, dtype=float)

    def bound(self, norm_sq_max: float) -> float:
        """|gain|, on any range."""
        del norm_sq_max  # the Protocol's argument; G' is constant
        return abs(self.gain)

    def roots(self, low: float, high: float) -> list[float]:
        """None: a constant G' never changes sign."""
        del low, high  # the Protocol's arguments
        return []

    @property
    def scale(self) -> float:
        """|gain|, 1 s if zero."""
        return abs(self.gain) or 1.0


@dataclass(frozen=True)
class PolynomialCasimir:
    """G' = Σᵢ cᵢ (L²)ⁱ with cᵢ in s/(N·m·s)²ⁱ (``coefficients``, lowest power first)."""

    coefficients: tuple[float, ...]
    form: ClassVar[str] = 'polynomial'
    #: (controller parameter, attribute) pairs the form is built from.
    parameters: ClassVar[tuple[tuple[str, str], ...]] = (
        ('casimir_coefficients', 'coefficients'),)

    def __post_init__(self) -> None:
        if not self.coefficients:
            raise ConfigError('casimir_coefficients: the polynomial form needs at least one '
                              'coefficient, got none')
        bad = [c for c in self.coefficients if not math.isfinite(c)]
        if bad:
            raise ConfigError(f'casimir_coefficients must be finite, got {list(self.coefficients)}')

    @property
    def _poly(self) -> np.polynomial.Polynomial:
        return np.polynomial.Polynomial(self.coefficients)

    def derivative(self, norm_sq: ArrayLike) -> Array:
        """G' = Σᵢ cᵢ (L²)ⁱ."""
        result: Array = np.polynomial.polynomial.polyval(np.asarray(norm_sq, dtype=float),
                                                         self.coefficients)
        return result

    def derivative_float(self, norm_sq: float) -> float:
        """G' of one float, by Horner's rule."""
        total = 0.0
        for c in reversed(self.coefficients):
            total = total * norm_sq + c
        return total

    def curvature(self, norm_sq: ArrayLike) -> Array:
        """G'' = Σᵢ i·cᵢ (L²)ⁱ⁻¹."""
        result: Array = self._poly.deriv()(np.asarray(norm_sq, dtype=float))
        return result

    def value(self, norm_sq: ArrayLike) -> Array:
        """G = Σᵢ cᵢ (L²)ⁱ⁺¹/(i+1)."""
        result: Array = self._poly.integ()(np.asarray(norm_sq, dtype=float))
        return result

    def bound(self, norm_sq_max: float) -> float:
        """Σᵢ |cᵢ| (L²_max)ⁱ, inf if it overflows."""
        with np.errstate(over='ignore', invalid='ignore'):
            powers = np.power(np.float64(norm_sq_max), np.arange(len(self.coefficients)))
            terms = np.abs(self.coefficients) * powers
            total = float(np.sum(terms[np.asarray(self.coefficients) != 0.0]))
        return total if math.isfinite(total) else math.inf

    def roots(self, low: float, high: float) -> list[float]:
        """The real roots in (low, high) where G' changes sign (not the even ones)."""
        found = []
        for root in self._poly.roots():
            x = float(root.real)
            if abs(root.imag) > 1e-12 * max(1.0, abs(x)) or not low < x < high:
                continue
            step = 1e-9 * max(abs(x), high - low)
            if self.derivative_float(x - step) * self.derivative_float(x + step) < 0.0:
                found.append(x)
        return sorted(found)

    @property
    def scale(self) -> float:
        """|c₀|, 1 s if zero."""
        return abs(self.coefficients[0]) or 1.0


def _log_cosh(x: Array) -> Array:
    """Return ln cosh x without overflow."""
    a = np.abs(x)
    result: Array = a + np.log1p(np.exp(-2.0 * a)) - math.log(2.0)
    return result


@dataclass(frozen=True)
class TanhCasimir:
    """G' = gain·tanh((L_ref² − L²)/W), W = 2·L_ref·w, bounded by |gain|.

    gain > 0 makes |L| = L_ref attract, gain < 0 repel (docs/physics.md §7).

    Attributes:
        gain: amplitude of G', s.
        reference: L_ref > 0, N·m·s, the |L| where G' changes sign.
        width: w > 0, N·m·s, the |L| half-width of the transition.
    """

    gain: float
    reference: float
    width: float
    form: ClassVar[str] = 'tanh'
    #: (controller parameter, attribute) pairs the form is built from.
    parameters: ClassVar[tuple[tuple[str, str], ...]] = (
        ('gain', 'gain'), ('casimir_reference_momentum', 'reference'),
        ('casimir_width', 'width'))

    def __post_init__(self) -> None:
        for name, value in (('gain', self.gain),
                            ('casimir_reference_momentum', self.reference),
                            ('casimir_width', self.width)):
            if not math.isfinite(value):
                raise ConfigError(f'{name} must be finite for the tanh Casimir, got {value}')
        if self.reference <= 0.0 or self.width <= 0.0:
            raise ConfigError('the tanh Casimir needs casimir_reference_momentum > 0 and '
                              f'casimir_width > 0 N·m·s, got {self.reference} and {self.width}')
        # L_ref² and 2·L_ref·w are what the torque divides and subtracts: finite and > 0
        square, scale = self.reference * self.reference, 2.0 * self.reference * self.width
        if not (math.isfinite(square) and math.isfinite(scale) and scale > 0.0):
            raise ConfigError('the tanh Casimir needs L_ref² and 2·L_ref·w finite and > 0, got '
                              f'casimir_reference_momentum {self.reference} and casimir_width '
                              f'{self.width} N·m·s')

    @property
    def _scale_sq(self) -> float:
        return 2.0 * self.reference * self.width

    def derivative(self, norm_sq: ArrayLike) -> Array:
        """G' = gain·tanh((L_ref² − L²)/W)."""
        x = np.asarray(norm_sq, dtype=float)
        result: Array = self.gain * np.tanh((self.reference ** 2 - x) / self._scale_sq)
        return result

    def derivative_float(self, norm_sq: float) -> float:
        """G' of one float."""
        return self.gain * math.tanh((self.reference ** 2 - norm_sq) / self._scale_sq)

    def curvature(self, norm_sq: ArrayLike) -> Array:
        """G'' = −(gain/W)/cosh²((L_ref² − L²)/W)."""
        x = np.asarray(norm_sq, dtype=float)
        w = self._scale_sq
        result: Array = -self.gain / w / np.cosh((self.reference ** 2 - x) / w) ** 2
        return result

    def value(self, norm_sq: ArrayLike) -> Array:
        """G = gain·W·[ln cosh(L_ref²/W) − ln cosh((L_ref² − L²)/W)]."""
        x = np.asarray(norm_sq, dtype=float)
        w, r = self._scale_sq, self.reference ** 2
        result: Array = self.gain * w * (_log_cosh(np.asarray(r / w)) - _log_cosh((r - x) / w))
        return result

    def bound(self, norm_sq_max: float) -> float:
        """|gain|, on any range."""
        del norm_sq_max  # the Protocol's argument; tanh is bounded everywhere
        return abs(self.gain)

    def roots(self, low: float, high: float) -> list[float]:
        """L_ref² if it lies in (low, high) and gain ≠ 0."""
        r = self.reference ** 2
        return [r] if low < r < high and self.gain != 0.0 else []

    @property
    def scale(self) -> float:
        """|gain|, 1 s if zero."""
        return abs(self.gain) or 1.0


#: The forms by the name the ``casimir`` parameter gives them.
CASIMIRS: dict[str, type[ConstantCasimir | PolynomialCasimir | TanhCasimir]] = {
    cls.form: cls for cls in (ConstantCasimir, PolynomialCasimir, TanhCasimir)}
#: The forms' names, in the registry's order.
FORMS = tuple(CASIMIRS)


def make_casimir(form: str, *, gain: float, coefficients: Sequence[float] = (),
                 reference_momentum: float = 1.0, width: float = 0.1) -> Casimir:
    """Build the Casimir of the controller parameters.

    Args:
        form: ``casimir``, a key of :data:`CASIMIRS`.
        gain: ``gain``, s.
        coefficients: ``casimir_coefficients``, s/(N·m·s)²ⁱ.
        reference_momentum: ``casimir_reference_momentum``, N·m·s.
        width: ``casimir_width``, N·m·s.

    Raises:
        ConfigError: an unknown form or a coefficient it cannot use, named with its value.
    """
    if not math.isfinite(gain):
        raise ConfigError(f'gain must be finite, got {gain}')
    cls = CASIMIRS.get(form)
    if cls is None:
        raise ConfigError(f'casimir must be one of {", ".join(FORMS)}, got {form!r}')
    values = {'gain': gain, 'casimir_coefficients': coefficients,
              'casimir_reference_momentum': reference_momentum, 'casimir_width': width}
    return cls(**{attribute: _field(values[parameter])  # type: ignore[arg-type]
                  for parameter, attribute in cls.parameters})


def _field(value: ArrayLike) -> float | tuple[float, ...]:
    """A parameter value as the form holds it: a float, or a tuple of floats."""
    array = np.asarray(value, dtype=float)
    return tuple(float(c) for c in array) if array.ndim else float(array)


def casimir_parameters(casimir: Casimir) -> dict[str, object]:
    """The ``msm_controller`` parameter values of ``casimir`` (inverse of :func:`make_casimir`)."""
    cls = CASIMIRS.get(getattr(casimir, 'form', ''))
    if cls is None or not isinstance(casimir, cls):
        raise ConfigError(f'no controller parameters for the Casimir {casimir!r}')
    values = {parameter: getattr(casimir, attribute) for parameter, attribute in cls.parameters}
    return {'casimir': cls.form,
            **{k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}}


def check_bounded(casimir: Casimir, momentum_norm_max: float, angular_rate_max: float) -> None:
    """Raise ConfigError unless τ_servo stays finite on the reachable range.

    That is |L| ≤ ``momentum_norm_max`` (N·m·s) and |ω| ≤ ``angular_rate_max`` (rad/s):
    |τ| ≤ max|G'|·|ω|²·|L| (eq. tau.servo.L).

    The controller passes the largest |L| and |ω| its input guard lets through; with H
    known (msm_paper) |L| ≤ √(2H·I_max).
    """
    norm_sq_max = float(momentum_norm_max) ** 2
    bound = casimir.bound(norm_sq_max)
    with np.errstate(over='ignore'):
        torque = bound * float(angular_rate_max) ** 2 * float(momentum_norm_max)
    if not (math.isfinite(bound) and math.isfinite(torque)):
        raise ConfigError(
            f'the {casimir.form} Casimir {casimir} makes the torque unbounded on the reachable '
            f'range |L| ≤ {momentum_norm_max:g} N·m·s, |ω| ≤ {angular_rate_max:g} rad/s '
            f"(max |2kC'| ≈ {bound:g} s): lower the coefficients or the degree")


@dataclass(frozen=True)
class SelectedSet:
    """A set of |L|² at fixed H that the MSM can end on.

    Attributes:
        norm_sq: |L|², (N·m·s)².
        kind: ``'major axis'``, ``'minor axis'`` (ends of the range) or ``'polhode'``
            (a root of G' inside it).
        stability: ``'attracting'``, ``'repelling'`` or ``'neutral'`` (G' = 0 at an end,
            or not changing sign).
    """

    norm_sq: float
    kind: Literal['major axis', 'minor axis', 'polhode']
    stability: Literal['attracting', 'repelling', 'neutral']

    @property
    def momentum_norm(self) -> float:
        """|L|, N·m·s."""
        return math.sqrt(self.norm_sq)


def selected_sets(casimir: Casimir, energy: float, moments: ArrayLike) -> list[SelectedSet]:
    """The candidate end states at energy H (J), ascending in |L|².

    For principal moments (kg·m², any order): the minor axis (2H·I_min), every sign change
    of G' inside, and the major axis (2H·I_max), each attracting or repelling
    (docs/physics.md §7).
    """
    values = np.asarray(moments, dtype=float)
    low, high = 2.0 * energy * float(values.min()), 2.0 * energy * float(values.max())

    def end(x: float, kind: Literal['major axis', 'minor axis'], towards: float) -> SelectedSet:
        g = casimir.derivative_float(x) * towards
        return SelectedSet(x, kind, 'attracting' if g > 0.0 else
                           'repelling' if g < 0.0 else 'neutral')

    inner = []
    for x in casimir.roots(low, high):
        step = 1e-6 * (high - low)
        falling = casimir.derivative_float(x - step) > casimir.derivative_float(x + step)
        inner.append(SelectedSet(x, 'polhode', 'attracting' if falling else 'repelling'))
    return [end(low, 'minor axis', -1.0), *inner, end(high, 'major axis', 1.0)]


def free_energy_multiplier(casimir: Casimir, moments: ArrayLike) -> float:
    """ζ_G = ζ/(2k) of the reported F = H + ζ_G·G: −1/(2·I_max·s_G), 1/(kg·m²·s).

    Negative, the paper's sign, so F decreases monotonically (docs/physics.md §7).
    """
    return -1.0 / (2.0 * float(np.max(moments)) * casimir.scale)
