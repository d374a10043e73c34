"""Linear stability of L(1), L(2), L(3) and of the canonical orbit, against simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msm_ros.physics.canonical import CanonicalField, momentum_from_canonical, orbit
from msm_ros.physics.convergence import casimir_deficit, fitted_decay_rate
from msm_ros.physics.metriplectic import target_axis
from msm_ros.apps.paper import run_continuous
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.physics.stability import (eq023_matrix, linear_decay_rate, orbit_jacobian,
                               orbit_transverse_block, predicted_decay_rate, stable_axes,
                               transverse_eigenvalues)

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])


@pytest.mark.parametrize('gain', [0.1, -0.1])
def test_only_the_target_axis_is_stable_and_the_intermediate_axis_never(gain):
    assert stable_axes(SIGMA, gain, 1.3) == [target_axis(SIGMA, gain)]
    assert np.max(transverse_eigenvalues(SIGMA, gain, 1, 1.3).real) > 0.0


@pytest.mark.parametrize('gain,axis', [(0.1, 2), (-0.1, 0), (0.1, 0), (-0.1, 2)])
def test_jacobian_trace_equals_the_closed_form_rate(gain, axis):
    assert linear_decay_rate(SIGMA, gain, axis, 1.7) == pytest.approx(
        predicted_decay_rate(SIGMA, gain, axis, 1.7), rel=1e-9)


@pytest.mark.parametrize('gain,initial', [(0.1, (0.1, 0.1, 1.0)), (-0.1, (0.1, 1.0, 0.1))])
def test_decay_rate_fitted_from_simulation_matches_the_jacobian_within_5_percent(gain, initial):
    times, momenta = run_continuous(SIGMA, gain, np.array(initial), 300.0, step=0.1)
    axis = target_axis(SIGMA, gain)
    final_norm = np.sqrt(2.0 * SIGMA.hamiltonian(momenta[0]) * SIGMA.principal_moments[axis])
    fitted = fitted_decay_rate(times, casimir_deficit(momenta, SIGMA, axis))
    assert fitted == pytest.approx(linear_decay_rate(SIGMA, gain, axis, final_norm), rel=0.05)


def test_eq023_is_the_printed_delta_p_linearization_with_two_hamiltonian_signs_flipped():
    moments, gain, rate = np.array([10.0, 5.0, 1.0]), 0.1, 0.3
    printed = orbit_transverse_block(orbit_jacobian(SIGMA, gain, rate, 'printed'))
    paper = eq023_matrix(moments, gain / 2.0, rate)
    corrected = paper.copy()
    corrected[2, 0], corrected[2, 3] = -paper[2, 0], -paper[2, 3]  # −I₂Ω²δχ₁, −Ωδp₃
    assert np.allclose(printed, corrected, atol=1e-7)
    assert not np.allclose(printed, paper, atol=1e-3)
    derived = orbit_transverse_block(orbit_jacobian(SIGMA, gain, rate))
    assert abs(derived[2, 2] - gain * (10 - 5) * rate ** 2 / 10) < 1e-7  # not 2β(I₁²−I₂²)Ω²


@pytest.mark.parametrize('moments,gain', [((5.0, 10.0, 1.0), 0.1), ((10.0, 1.0, 5.0), -0.1)])
def test_orbit_block_has_the_reduced_eigenvalues_plus_a_neutral_pair(moments, gain):
    sigma, rate = InertiaTensor.from_values(moments), 0.3
    block = orbit_transverse_block(orbit_jacobian(sigma, gain, rate))
    eigenvalues = np.sort_complex(np.linalg.eigvals(block))
    axis = int(np.flatnonzero(sigma.principal_moments == moments[1])[0])
    reduced = transverse_eigenvalues(sigma, gain, axis, moments[1] * rate)
    expected = np.sort_complex(np.concatenate([reduced, [1j * rate, -1j * rate]]))
    assert np.allclose(eigenvalues, expected, atol=1e-6)


def test_printed_eq023_contradicts_the_papers_claim_for_the_major_axis():
    """Axis 2 major, β > 0: the derived block decays, eq023 has a growing mode."""
    sigma, moments, gain, rate = InertiaTensor.from_values([5, 10, 1]), np.array([5, 10, 1.0]), \
        0.1, 0.3
    derived = orbit_transverse_block(orbit_jacobian(sigma, gain, rate))
    assert np.max(np.linalg.eigvals(derived).real) < 1e-9
    assert np.max(np.linalg.eigvals(eq023_matrix(moments, gain / 2, rate)).real) > 0.1


def _off_cylinder(moments, gain, duration) -> tuple[float, float]:
    """|ω⊥|/|ω| at start and end of a 6-D run from a perturbed orbit (Ω = 1 rad/s)."""
    sigma = InertiaTensor.from_values(moments)
    y0 = orbit(sigma, 1.0, 0.0) + np.array([0.01, 0.0, -0.01, 0.02, 0.0, 0.01])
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
def test_perturbations_off_the_cylinder_decay_only_on_the_target_axis(moments, gain, duration,
                                                                       decays):
    start, end = _off_cylinder(moments, gain, duration)
    assert (end < start / 5.0) if decays else (end > start * 5.0)
