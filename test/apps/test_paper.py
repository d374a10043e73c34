# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's six cases: continuous-law reference against scipy, table and figures."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from msm_ros.apps.paper import (
    CASES,
    DESIGN_CASES,
    PAPER_INERTIA,
    case_metrics,
    graph_params,
    main,
    run_continuous,
)
from msm_ros.controller.parameters import check_controller, controller_casimir, controller_specs
from msm_ros.law.convergence import fit_decay, settling_time
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.spec import parse_parameters

SIGMA = InertiaTensor.from_values(PAPER_INERTIA)


@pytest.mark.parametrize('case', CASES, ids=[case.name for case in CASES])
def test_continuous_run_matches_dop853_and_reaches_the_target(case):
    law = MetriplecticLaw(SIGMA, case.gain)
    times, momenta = run_continuous(np.array(case.initial), law, 1500.0)
    field = law.field
    reference = solve_ivp(lambda t, y: field(y), (0.0, 1500.0), case.initial, method='DOP853',
                          rtol=1e-11, atol=1e-13, t_eval=times[::50])
    assert np.max(np.abs(reference.y.T - momenta[::50])) < 1e-6
    metrics = case_metrics(times, momenta, law)
    assert metrics['target_axis'] == ('L(1)' if case.gain > 0 else 'L(3)')
    assert metrics['target_moment'] == (10.0 if case.gain > 0 else 1.0)
    assert abs(metrics['norm_relative_error']) < 1e-6
    assert metrics['max_relative_energy_drift'] < 1e-12
    assert metrics['time_to_0.1deg'] is not None
    assert metrics['fitted_rate'] == pytest.approx(metrics['predicted_rate'], rel=0.05)


def test_settling_time_is_the_last_entry_below_threshold():
    times = np.arange(6.0)
    assert settling_time(times, np.array([5, 3, 0.5, 2, 0.5, 0.2]), 1.0) == 4.0
    assert settling_time(times, np.array([5, 3, 0.5, 2, 0.5, 2.0]), 1.0) is None
    # a sample at the threshold has not settled; all below from the start: the first time
    assert settling_time(times, np.array([5, 3, 0.5, 1.0, 0.5, 0.2]), 1.0) == 4.0
    assert settling_time(times, np.full(6, 0.5), 1.0) == 0.0


def test_fitted_decay_rate_recovers_an_exponential_with_ripple():
    times = np.linspace(0.0, 400.0, 4001)
    deficit = 1e-2 * np.exp(-0.03 * times) * (1.0 + 0.3 * np.cos(0.6 * times))
    fit = fit_decay(times, deficit)
    assert fit.rate == pytest.approx(0.03, rel=0.01)
    assert fit.end == 400.0 and 0.0 < fit.start < 100.0  # |δ| < 1e-3 from t ≈ 77 s


def test_msm_paper_writes_twelve_figures_and_the_table(tmp_path):
    assert main(['--output-dir', str(tmp_path), '--duration', '20', '--graph', 'none']) == 0
    assert sorted(p.name for p in tmp_path.glob('figure*.png')) == [
        f'figure{i:02d}.png' for i in range(1, 13)]
    table = (tmp_path / 'table.md').read_text()
    assert table.count('| continuous |') == 6


@pytest.mark.parametrize('case', DESIGN_CASES, ids=[case.name for case in DESIGN_CASES])
def test_designed_casimir_ends_on_its_polhode_at_the_linear_rate(case):
    law = case.law(SIGMA)
    times, momenta = run_continuous(np.array(case.initial), law, 300.0)
    metrics = case_metrics(times, momenta, law)
    assert metrics['target_axis'] is None and metrics['target_norm'] == pytest.approx(0.6)
    assert abs(metrics['norm_relative_error']) < 1e-6
    assert metrics['max_relative_energy_drift'] < 1e-12
    assert metrics['fitted_rate'] == pytest.approx(metrics['predicted_rate'], rel=0.02)
    # the params file of its graph run builds the same Casimir in the controller
    document = yaml.safe_load(graph_params(case, 10.0, 0.1, 0.1))
    raw = {**document['/**']['ros__parameters'], **document['/msm_controller']['ros__parameters']}
    values = parse_parameters(controller_specs(), raw, check=check_controller)
    assert controller_casimir(values) == case.casimir


def test_msm_paper_design_cases_write_their_figures_and_rows(tmp_path):
    assert main(['--output-dir', str(tmp_path), '--duration', '20', '--graph', 'none',
                 '--cases', 'design']) == 0
    assert sorted(p.name for p in tmp_path.glob('figure*.png')) == [
        f'figure{i:02d}.png' for i in range(13, 17)]
    table = (tmp_path / 'table.md').read_text()
    assert table.count('| continuous |') == 2 and table.count('polhode') == 2
