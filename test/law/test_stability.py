# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Linear stability of L(1), L(2), L(3) and of the canonical orbit, against simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msm_ros.apps.paper import run_continuous
from msm_ros.law.canonical import CanonicalField, momentum_from_canonical, orbit
from msm_ros.law.casimir import TanhCasimir
from msm_ros.law.convergence import casimir_deficit, fit_decay
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.stability import (
    eq023_matrix,
    linear_decay_rate,
    orbit_jacobian,
    orbit_transverse_block,
    polhode_decay_rate,
    stable_axes,
    transverse_eigenvalues,
)
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.rigid_body import InertiaTensor

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])


@pytest.mark.parametrize('gain', [0.1, -0.1])
def test_only_the_target_axis_is_stable_never_the_middle_one(gain):
    law = MetriplecticLaw(SIGMA, gain)
    assert stable_axes(law, momentum_norm=1.3) == [law.target_axis]
    assert np.max(transverse_eigenvalues(1.3, law, 1).real) > 0.0


@pytest.mark.parametrize('gain,axis', [(0.1, 2), (-0.1, 0), (0.1, 0), (-0.1, 2)])
def test_jacobian_trace_equals_the_closed_form_rate(gain, axis):
    law = MetriplecticLaw(SIGMA, gain)
    assert linear_decay_rate(1.7, law, axis) == pytest.approx(law.decay_rate(1.7, axis=axis),
                                                              rel=1e-9)


@pytest.mark.parametrize('gain,initial', [(0.1, (0.1, 0.1, 1.0)), (-0.1, (0.1, 1.0, 0.1))])
def test_fitted_decay_rate_matches_the_jacobian_within_5_percent(gain, initial):
    law = MetriplecticLaw(SIGMA, gain)
    times, momenta = run_continuous(np.array(initial), law, 300.0, step=0.1)
    axis = law.target_axis
    final_norm = np.sqrt(2.0 * SIGMA.hamiltonian(momenta[0]) * SIGMA.principal_moments[axis])
    fitted = fit_decay(times, casimir_deficit(momenta, SIGMA, axis)).rate
    assert fitted == pytest.approx(linear_decay_rate(final_norm, law, axis), rel=0.05)


def test_eq023_is_printed_delta_p_with_two_h_signs_flipped():
    moments, gain, rate = np.array([10.0, 5.0, 1.0]), 0.1, 0.3
    law = MetriplecticLaw(SIGMA, gain)
    printed = orbit_transverse_block(orbit_jacobian(rate, law, dissipation='printed'))
    paper = eq023_matrix(moments, gain / 2.0, rate)
    corrected = paper.copy()
    corrected[2, 0], corrected[2, 3] = -paper[2, 0], -paper[2, 3]  # −I₂Ω²δχ₁, −Ωδp₃
    assert np.allclose(printed, corrected, atol=1e-7)
    assert not np.allclose(printed, paper, atol=1e-3)
    derived = orbit_transverse_block(orbit_jacobian(rate, law))
    assert abs(derived[2, 2] - gain * (10 - 5) * rate ** 2 / 10) < 1e-7  # not 2β(I₁²−I₂²)Ω²


@pytest.mark.parametrize('moments,gain', [((5.0, 10.0, 1.0), 0.1), ((10.0, 1.0, 5.0), -0.1)])
def test_orbit_block_has_reduced_eigenvalues_and_a_neutral_pair(moments, gain):
    sigma, rate = InertiaTensor.from_values(moments), 0.3
    block = orbit_transverse_block(orbit_jacobian(rate, MetriplecticLaw(sigma, gain)))
    eigenvalues = np.sort_complex(np.linalg.eigvals(block))
    axis = int(np.flatnonzero(sigma.principal_moments == moments[1])[0])
    reduced = transverse_eigenvalues(moments[1] * rate, MetriplecticLaw(sigma, gain), axis)
    expected = np.sort_complex(np.concatenate([reduced, [1j * rate, -1j * rate]]))
    assert np.allclose(eigenvalues, expected, atol=1e-6)


def test_printed_eq023_contradicts_the_paper_on_the_major_axis():
    """Axis 2 major, β > 0: the derived block decays, eq023 has a growing mode."""
    sigma, moments, gain, rate = InertiaTensor.from_values([5, 10, 1]), np.array([5, 10, 1.0]), \
        0.1, 0.3
    derived = orbit_transverse_block(orbit_jacobian(rate, MetriplecticLaw(sigma, gain)))
    assert np.max(np.linalg.eigvals(derived).real) < 1e-9
    assert np.max(np.linalg.eigvals(eq023_matrix(moments, gain / 2, rate)).real) > 0.1


def _off_cylinder(moments, gain, duration) -> tuple[float, float]:
    """|ω⊥|/|ω| at start and end of a 6-D run from a perturbed orbit (Ω = 1 rad/s)."""
    sigma = InertiaTensor.from_values(moments)
    y0 = orbit(0.0, 1.0, sigma) + np.array([0.01, 0.0, -0.01, 0.02, 0.0, 0.01])
    run = solve_ivp(lambda t, y: CanonicalField(sigma, gain)(y), (0.0, duration), y0,
                    method='DOP853', rtol=1e-10, atol=1e-12)
    omega = sigma.angular_velocity(momentum_from_canonical(run.y[:3].T, run.y[3:].T))
    off = np.linalg.norm(omega[:, [0, 2]], axis=1) / np.linalg.norm(omega, axis=1)
    return float(off[0]), float(np.max(off[-50:]))


@pytest.mark.parametrize('moments,gain,duration,decays', [
    ((5.0, 10.0, 1.0), 0.1, 30.0, True),     # axis 2 major, gain > 0
    ((10.0, 1.0, 5.0), -0.1, 60.0, True),    # axis 2 minor, gain < 0
    ((10.0, 5.0, 1.0), 0.1, 10.0, False),    # axis 2 intermediate
    ((10.0, 1.0, 5.0), 0.1, 60.0, False),    # axis 2 minor, gain > 0
])
def test_perturbations_off_cylinder_decay_only_on_target_axis(moments, gain, duration, decays):
    start, end = _off_cylinder(moments, gain, duration)
    assert (end < start / 5.0) if decays else (end > start * 5.0)


@pytest.mark.parametrize('gain', [1.0, -1.0])
def test_selected_polhode_attracts_or_repels_at_averaged_rate(gain):
    # 2kC' = gain·tanh((0.36 − L²)/0.12): falling through zero at |L| = 0.6 (gain > 0)
    # attracts, rising (gain < 0) repels; near the polhode ln|δ| has slope −r
    law = MetriplecticLaw(SIGMA, casimir=TanhCasimir(gain, 0.6, 0.1))
    start = np.array([0.45, 0.3, 0.25])
    start *= 0.6 * (1 + (1e-7 if gain > 0 else 1e-10)) / np.linalg.norm(start)
    rate = polhode_decay_rate(law, start)
    assert np.sign(rate) == np.sign(gain) and abs(rate) > 0.1
    method, state, deficits = GaussLegendre(3), start, []
    times = np.arange(0.0, 60.0 + 1e-9, 0.1)  # a few precession periods, δ stays linear
    for _ in times:
        deficits.append(abs(state @ state - 0.36))
        state = method.step(law.field, state, 0.1).y
    slope = np.polyfit(times, np.log(deficits), 1)[0]
    assert -slope == pytest.approx(rate, rel=0.03)
