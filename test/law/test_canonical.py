# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The canonical (χ, p) model of paper §4: reduction, orbit, singularity guard."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msm_ros.law.canonical import (
    CanonicalField,
    CanonicalPlant,
    EulerSingularityError,
    canonical_from_momentum,
    check_chart,
    euler_attitude,
    euler_matrix,
    euler_matrix_inverse,
    momentum_from_canonical,
    orbit,
)
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
RNG = np.random.default_rng(5)


def _states(count: int) -> np.ndarray:
    """Random (χ, p) with |sin χ₁| ≥ 0.3."""
    chi = RNG.uniform(-np.pi, np.pi, (count, 3))
    chi[:, 0] = RNG.uniform(0.3, np.pi - 0.3, count)
    momenta = RNG.normal(size=(count, 3))
    return np.hstack([chi, canonical_from_momentum(chi, momenta)])


def test_euler_matrix_maps_angle_rates_to_body_rates():
    chi, chi_dot, eps = np.array([0.7, 0.3, -1.1]), np.array([0.2, -0.5, 0.9]), 1e-6
    turn = euler_attitude(chi - eps * chi_dot).inv() * euler_attitude(chi + eps * chi_dot)
    assert np.allclose(turn.as_rotvec() / (2 * eps), euler_matrix(chi) @ chi_dot, atol=1e-9)
    assert np.allclose(euler_matrix(chi) @ euler_matrix_inverse(chi), np.eye(3), atol=1e-15)


@pytest.mark.parametrize('gain', [0.1, -0.1])
def test_derived_delta_p_maps_to_the_servo_torque_exactly(gain):
    y = _states(20)
    delta_p = CanonicalField(SIGMA, gain)(y) - CanonicalField(SIGMA, 0.0)(y)
    momenta = momentum_from_canonical(y[:, :3], y[:, 3:])
    torque = MetriplecticLaw(SIGMA, gain).torque(SIGMA.angular_velocity(momenta))
    assert np.allclose(momentum_from_canonical(y[:, :3], delta_p[:, 3:]), torque,
                       rtol=0, atol=1e-14)
    assert np.allclose(delta_p[:, :3], 0.0)  # dissipation only in ṗ


def _reduction_residual(field: CanonicalField, y: np.ndarray) -> float:
    """max |dL/dt along the 6-D flow − eq. MPdotL| by a central difference along f."""
    eps = 1e-6
    forward, backward = y + eps * field(y), y - eps * field(y)
    rate = (momentum_from_canonical(forward[:, :3], forward[:, 3:])
            - momentum_from_canonical(backward[:, :3], backward[:, 3:])) / (2 * eps)
    momenta = momentum_from_canonical(y[:, :3], y[:, 3:])
    return float(np.max(np.abs(rate - MetriplecticLaw(SIGMA, field.gain).field(momenta))))


def test_canonical_system_with_derived_delta_p_reduces_to_mpdotl():
    assert _reduction_residual(CanonicalField(SIGMA, 0.1), _states(20)) < 1e-7


def test_printed_eq021_neither_reduces_to_mpdotl_nor_keeps_h():
    y = _states(20)
    printed = CanonicalField(SIGMA, 0.1, dissipation='printed')
    assert _reduction_residual(printed, y) > 1e-3
    delta_p = printed(y)[:, 3:] - CanonicalField(SIGMA, 0.0)(y)[:, 3:]
    power = np.einsum('ij,ij->i', CanonicalField(SIGMA, 0.0)(y)[:, :3], delta_p)  # χ̇·Δp
    assert np.max(np.abs(power)) > 1e-3


def test_six_dimensional_run_tracks_the_reduced_run_to_1e_9():
    initial_l, chi0 = np.array([1.0, 0.1, 0.1]), np.array([1.2, 0.3, 0.4])
    y0 = np.concatenate([chi0, canonical_from_momentum(chi0, initial_l)])
    times = np.linspace(0.0, 40.0, 401)
    options = {'method': 'DOP853', 'rtol': 1e-12, 'atol': 1e-14, 't_eval': times}
    full = solve_ivp(lambda t, y: CanonicalField(SIGMA, 0.1)(y), (0, 40), y0, **options)
    reduced = solve_ivp(lambda t, y: MetriplecticLaw(SIGMA, 0.1).field(y), (0, 40), initial_l,
                        **options)
    assert np.min(np.abs(np.sin(full.y[0]))) > 0.3  # away from the singularity
    omega_full = SIGMA.angular_velocity(momentum_from_canonical(full.y[:3].T, full.y[3:].T))
    assert np.max(np.abs(omega_full - SIGMA.angular_velocity(reduced.y.T))) < 1e-9


@pytest.mark.parametrize('gain', [0.1, -0.1, 0.0])
def test_paper_orbit_solves_eq022_with_zero_dissipation(gain):
    rate, times = 0.3, np.array([0.0, 1.7, 12.0])
    states = orbit(times, rate, SIGMA, precession_0=0.4)
    derivative = CanonicalField(SIGMA, gain)(states)
    assert np.allclose(derivative[:, :3], [0.0, rate, 0.0], atol=1e-15)  # χ̇* of eq. 019
    assert np.allclose(derivative[:, 3:], 0.0, atol=1e-15)  # ṗ* = 0: Δp vanishes there
    momenta = momentum_from_canonical(states[:, :3], states[:, 3:])
    assert np.allclose(SIGMA.angular_velocity(momenta), [0.0, rate, 0.0])  # ω* = Ωe₂


def test_singular_chart_is_refused_with_a_clear_error():
    with pytest.raises(EulerSingularityError, match='sin χ₁'):
        check_chart([0.0, 0.2, 0.3])
    check_chart([np.pi / 2, 0.0, 0.0])


def test_canonical_plant_recharts_and_tracks_the_reduced_plant():
    """Case L(0) = (1, .1, .1) sweeps the body 3-axis through the chart pole within seconds."""
    canonical = CanonicalPlant(SIGMA, np.array([1.0, 0.1, 0.1]), 0.02)
    reduced = RigidBodyPlant(SIGMA, np.array([1.0, 0.1, 0.1]), 0.02)
    for _ in range(300):
        torque = MetriplecticLaw(SIGMA, 0.1).torque(reduced.angular_velocity)
        canonical.advance(torque, 0.1)
        reduced.advance(torque, 0.1)
    assert canonical.recharts > 0
    assert np.max(np.abs(canonical.momentum - reduced.momentum)) < 1e-7
    assert (canonical.attitude.inv() * reduced.attitude).magnitude() < 1e-6


@pytest.mark.dds
def test_canonical_simulator_runs_the_graph_like_the_reduced(tmp_path):
    import json
    import subprocess

    from msm_ros.apps.paper import CASES, graph_params
    from support.paths import executable
    finals = {}
    for model in ('reduced', 'canonical'):
        params, summary = tmp_path / f'{model}.yaml', tmp_path / f'{model}.json'
        params.write_text(graph_params(CASES[0], 20.0, 0.1, 0.05, model=model))
        subprocess.run([executable('msm_graph'), '--params-file', str(params), '--summary-json',
                        str(summary)], check=True, capture_output=True, timeout=300)
        result = json.loads(summary.read_text())
        assert result['steps'] == 200 and result['missed_replies'] == 0
        finals[model] = np.array(result['angular_momentum'])
    assert np.max(np.abs(finals['canonical'] - finals['reduced'])) < 1e-7
    assert np.max(np.abs(finals['reduced'] - CASES[0].initial)) > 1e-3  # it did move
