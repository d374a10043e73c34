# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The Casimir C(L²) of the MSM as a choice of forms (pure; SI units, body frame).

Any function C(L²) of |L|² is a Casimir of the rigid-body bracket (eq. Li.Poisson.Lj ff.),
and the servo torque only ever uses its derivative (eq. tau.servo.L)::

    τ_servo = 2kC'(L²) [ω² L − (ω·L) ω]

The paper's k and ζ never appear apart from C in the dynamics (Γ = (k/ζ)(ω²𝟙 − ωω),
eq. Gamma.Rigidbody.01, so ζ(A, C) = 2kC'·(…), eq. MPdotL), so the forms here are written
for the product **G(L²) = 2kC(L²)** with G(0) = 0: its derivative G' = 2kC' (s) is the gain
the torque uses, G itself (s·(N·m·s)²) is the Casimir the analysis reports.

Forms (the parameter ``casimir`` of ``msm_controller``):

* ``constant`` — G' = ``gain`` (the paper's numerical examples; today's default),
  G = gain·L².
* ``polynomial`` — G' = Σᵢ cᵢ (L²)ⁱ, cᵢ = ``casimir_coefficients[i]`` in s/(N·m·s)²ⁱ,
  G = Σᵢ cᵢ (L²)ⁱ⁺¹/(i+1).
* ``tanh`` (bounded, |G'| < |gain|) — G' = gain·tanh((L_ref² − L²)/W) with
  W = 2·L_ref·w, L_ref = ``casimir_reference_momentum`` and w = ``casimir_width``
  (both N·m·s; near L_ref the argument is ≈ (L_ref − |L|)/w),
  G = gain·W·[ln cosh(L_ref²/W) − ln cosh((L_ref² − L²)/W)].

**What a sign change of C' does.** d|L|²/dt = 2L·τ = 2G'(L²)·|ω × L|² (τ·ω = 0, so H is
conserved): |L|² grows where G' > 0 and shrinks where G' < 0, and nothing moves where
G' = 0 or L is on a principal axis. At fixed H the reachable |L|² is [2H·I_min, 2H·I_max]
(the minor and the major axis). A root L_ref² of G' inside that range where G' goes from
+ to − (G'' < 0) attracts |L|²: the torque vanishes there and the body relaxes onto the
torque-free motion (the polhode) with |L| = L_ref at the same H. A root where G' goes from
− to + repels. An end of the range attracts when G' pushes towards it (G' > 0 at the major
end, G' < 0 at the minor end). :func:`selected_sets` lists them; near an interior root the
deficit δ = |L|² − L_ref² obeys dδ/dt ≈ 2G''(L_ref²)·|ω × L|²·δ.

**Free energy** (eq. free.energy.F.rigidbody). F = H + ζC = H + ζ_G·G with ζ_G = ζ/(2k).
dG/dt = G'·d|L|²/dt = 2G'²|ω × L|² ≥ 0 for every form, so with the paper's sign (ζ < 0,
k > 0 so that Γ is semi-definite) F decreases monotonically, whatever the sign of G'. ζ
does not enter the motion; the analysis uses ζ_G = −1/(2·I_max·s_G) with s_G the form's
gain scale (:attr:`Casimir.scale`, s), which for the constant form with gain > 0 gives
F = H − L²/(2I_max) ≥ 0, zero exactly on the major axis (eq. rigidbody.CMS.equilibrium).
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
           'free_energy_multiplier', 'casimir_parameters']

#: The forms, as the ``casimir`` parameter names them.
FORMS = ('constant', 'polynomial', 'tanh')


@runtime_checkable
class Casimir(Protocol):
    """G(L²) = 2kC(L²) (module docstring); arguments are |L|² in (N·m·s)²."""

    @property
    def form(self) -> str:
        """The form's name (:data:`FORMS`)."""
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

    def derivative(self, norm_sq: ArrayLike) -> Array:
        return np.full_like(np.asarray(norm_sq, dtype=float), self.gain)

    def derivative_float(self, norm_sq: float) -> float:
        return self.gain

    def curvature(self, norm_sq: ArrayLike) -> Array:
        return np.zeros_like(np.asarray(norm_sq, dtype=float))

    def value(self, norm_sq: ArrayLike) -> Array:
        return self.gain * np.asarray(norm_sq, dtype=float)

    def bound(self, norm_sq_max: float) -> float:
        return abs(self.gain)

    def roots(self, low: float, high: float) -> list[float]:
        return []

    @property
    def scale(self) -> float:
        return abs(self.gain) or 1.0


@dataclass(frozen=True)
class PolynomialCasimir:
    """G' = Σᵢ cᵢ (L²)ⁱ with cᵢ in s/(N·m·s)²ⁱ (``coefficients``, lowest power first)."""

    coefficients: tuple[float, ...]
    form: ClassVar[str] = 'polynomial'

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
        result: Array = np.polynomial.polynomial.polyval(np.asarray(norm_sq, dtype=float),
                                                         self.coefficients)
        return result

    def derivative_float(self, norm_sq: float) -> float:
        total = 0.0
        for c in reversed(self.coefficients):  # Horner
            total = total * norm_sq + c
        return total

    def curvature(self, norm_sq: ArrayLike) -> Array:
        result: Array = self._poly.deriv()(np.asarray(norm_sq, dtype=float))
        return result

    def value(self, norm_sq: ArrayLike) -> Array:
        result: Array = self._poly.integ()(np.asarray(norm_sq, dtype=float))
        return result

    def bound(self, norm_sq_max: float) -> float:
        with np.errstate(over='ignore', invalid='ignore'):
            powers = np.power(np.float64(norm_sq_max), np.arange(len(self.coefficients)))
            terms = np.abs(self.coefficients) * powers
            total = float(np.sum(terms[np.asarray(self.coefficients) != 0.0]))
        return total if math.isfinite(total) else math.inf

    def roots(self, low: float, high: float) -> list[float]:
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
        return abs(self.coefficients[0]) or 1.0


def _log_cosh(x: Array) -> Array:
    """ln cosh x without overflow."""
    a = np.abs(x)
    result: Array = a + np.log1p(np.exp(-2.0 * a)) - math.log(2.0)
    return result


@dataclass(frozen=True)
class TanhCasimir:
    """G' = gain·tanh((L_ref² − L²)/W), W = 2·L_ref·w (bounded by |gain|); gain > 0 makes
    |L| = L_ref attract, gain < 0 repel (module docstring).

    Attributes:
        gain: amplitude of G', s.
        reference: L_ref > 0, N·m·s, the |L| where G' changes sign.
        width: w > 0, N·m·s, the |L| half-width of the transition.
    """

    gain: float
    reference: float
    width: float
    form: ClassVar[str] = 'tanh'

    def __post_init__(self) -> None:
        for name, value in (('gain', self.gain),
                            ('casimir_reference_momentum', self.reference),
                            ('casimir_width', self.width)):
            if not math.isfinite(value):
                raise ConfigError(f'{name} must be finite for the tanh Casimir, got {value}')
        if self.reference <= 0.0 or self.width <= 0.0:
            raise ConfigError('the tanh Casimir needs casimir_reference_momentum > 0 and '
                              f'casimir_width > 0 N·m·s, got {self.reference} and {self.width}')

    @property
    def _scale_sq(self) -> float:
        return 2.0 * self.reference * self.width

    def derivative(self, norm_sq: ArrayLike) -> Array:
        x = np.asarray(norm_sq, dtype=float)
        result: Array = self.gain * np.tanh((self.reference ** 2 - x) / self._scale_sq)
        return result

    def derivative_float(self, norm_sq: float) -> float:
        return self.gain * math.tanh((self.reference ** 2 - norm_sq) / self._scale_sq)

    def curvature(self, norm_sq: ArrayLike) -> Array:
        x = np.asarray(norm_sq, dtype=float)
        w = self._scale_sq
        result: Array = -self.gain / w / np.cosh((self.reference ** 2 - x) / w) ** 2
        return result

    def value(self, norm_sq: ArrayLike) -> Array:
        x = np.asarray(norm_sq, dtype=float)
        w, r = self._scale_sq, self.reference ** 2
        result: Array = self.gain * w * (_log_cosh(np.asarray(r / w)) - _log_cosh((r - x) / w))
        return result

    def bound(self, norm_sq_max: float) -> float:
        return abs(self.gain)

    def roots(self, low: float, high: float) -> list[float]:
        r = self.reference ** 2
        return [r] if low < r < high and self.gain != 0.0 else []

    @property
    def scale(self) -> float:
        return abs(self.gain) or 1.0


def make_casimir(form: str, *, gain: float, coefficients: Sequence[float] = (),
                 reference_momentum: float = 1.0, width: float = 0.1) -> Casimir:
    """The Casimir of the controller parameters ``casimir`` (the form), ``gain`` (s),
    ``casimir_coefficients``, ``casimir_reference_momentum`` and ``casimir_width`` (N·m·s).

    Raises:
        ConfigError: an unknown form or a coefficient it cannot use, named with its value.
    """
    if not math.isfinite(gain):
        raise ConfigError(f'gain must be finite, got {gain}')
    if form == 'constant':
        return ConstantCasimir(float(gain))
    if form == 'polynomial':
        return PolynomialCasimir(tuple(float(c) for c in coefficients))
    if form == 'tanh':
        return TanhCasimir(float(gain), float(reference_momentum), float(width))
    raise ConfigError(f'casimir must be one of {", ".join(FORMS)}, got {form!r}')


def casimir_parameters(casimir: Casimir) -> dict[str, object]:
    """The ``msm_controller`` parameter values of ``casimir`` (inverse of :func:`make_casimir`)."""
    if isinstance(casimir, ConstantCasimir):
        return {'casimir': 'constant', 'gain': casimir.gain}
    if isinstance(casimir, PolynomialCasimir):
        return {'casimir': 'polynomial', 'casimir_coefficients': list(casimir.coefficients)}
    if isinstance(casimir, TanhCasimir):
        return {'casimir': 'tanh', 'gain': casimir.gain,
                'casimir_reference_momentum': casimir.reference, 'casimir_width': casimir.width}
    raise ConfigError(f'no controller parameters for the Casimir {casimir!r}')


def check_bounded(casimir: Casimir, momentum_norm_max: float, angular_rate_max: float) -> None:
    """Raise ConfigError unless τ_servo stays finite for |L| ≤ ``momentum_norm_max`` (N·m·s)
    and |ω| ≤ ``angular_rate_max`` (rad/s): |τ| ≤ max|G'|·|ω|²·|L| (eq. tau.servo.L).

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
    """The candidate end states at energy H (J) for principal moments (kg·m², any order),
    ascending in |L|²: the minor axis (2H·I_min), every sign change of G' inside, and the
    major axis (2H·I_max), each attracting or repelling (module docstring)."""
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
    """ζ_G = ζ/(2k) of the reported F = H + ζ_G·G: −1/(2·I_max·s_G), 1/(kg·m²·s) (module
    docstring; negative, the paper's sign, so F decreases monotonically)."""
    return -1.0 / (2.0 * float(np.max(moments)) * casimir.scale)
