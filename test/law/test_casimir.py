# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The Casimir forms (msm_ros.law.casimir): G' is the derivative of G, the constant form is
today's torque bit for bit, a sign change of 2kC' selects a polhode with the chosen |L| at the
same H (attracting for + → −, repelling for − → +), and unusable forms are refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msm_ros.controller.core import ControllerCore
from msm_ros.controller.parameters import check_controller, controller_specs
from msm_ros.errors import ConfigError
from msm_ros.law.casimir import (
    ConstantCasimir,
    PolynomialCasimir,
    TanhCasimir,
    check_bounded,
    free_energy_multiplier,
    make_casimir,
    selected_sets,
)
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.spec import parse_parameters

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])
L0 = np.array([1.0, 0.1, 0.1])  # the paper's L(0): H = 0.056 J, |L| ∈ [0.335, 1.058] N·m·s
H0 = float(PAPER.hamiltonian(L0))
FORMS = [ConstantCasimir(0.3), PolynomialCasimir((0.2, -0.5, 0.1)),
         TanhCasimir(1.0, 0.6, 0.1), TanhCasimir(-0.4, 0.8, 0.05)]


@pytest.mark.parametrize('casimir', FORMS, ids=lambda c: c.form)
def test_each_form_is_zero_at_zero_with_numeric_derivatives(casimir):
    x = np.linspace(0.05, 1.5, 40)
    h = 1e-6
    assert float(casimir.value(0.0)) == 0.0
    np.testing.assert_allclose(casimir.derivative(x),
                               (casimir.value(x + h) - casimir.value(x - h)) / (2 * h),
                               rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(casimir.curvature(x),
                               (casimir.derivative(x + h) - casimir.derivative(x - h)) / (2 * h),
                               rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose([casimir.derivative_float(v) for v in x.tolist()],
                               casimir.derivative(x), rtol=1e-14, atol=1e-15)


def test_constant_law_torque_is_bit_for_bit_the_numbers_of_main():
    # hex floats computed with main's MetriplecticLaw (before the Casimir forms)
    law = MetriplecticLaw(PAPER, 0.1)
    expected = ['0x1.e2584f4c6e6dap-11', '-0x1.4f8b588e368f4p-16', '-0x1.e03f705857b00p-11']
    assert [x.hex() for x in law.torque_floats((0.1, 0.02, 0.1))] == expected
    assert [float(x).hex() for x in law.torque(np.array([0.1, 0.02, 0.1]))] == expected
    full = MetriplecticLaw(InertiaTensor.from_values([3.0, 0.2, 0.1, 0.2, 2.0, 0.0, 0.1, 0.0,
                                                      1.0]), -0.3)
    assert [x.hex() for x in full.torque_floats((0.3, -0.2, 0.5))] == [
        '-0x1.930be0ded288dp-5', '0x1.3a92a30553266p-9', '0x1.f36262cba732bp-6']
    assert float(law.casimir_rate(L0)).hex() == '0x1.b14587c98d7d7p-10'
    assert law.decay_rate(1.0).hex() == '0x1.47ae147ae147cp-7'
    # the explicit constant form is stored as the gain: the same law, the same fast path
    explicit = MetriplecticLaw(PAPER, casimir=ConstantCasimir(0.1))
    assert explicit == law and explicit.casimir is None


def test_default_controller_parameters_give_the_constant_law():
    pipeline = ControllerCore.from_parameters(parse_parameters(controller_specs()))
    assert pipeline.law == MetriplecticLaw(pipeline.inertia, 0.1)
    reply = pipeline.on_sample(1, 'body', (0.1, 0.02, 0.1), now=0.0)
    assert [x.hex() for x in reply.torque] == [
        '0x1.e2584f4c6e6dap-11', '-0x1.4f8b588e368f4p-16', '-0x1.e03f705857b00p-11']


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-2))
def test_non_constant_torque_uses_c_prime_at_norm_workless(omega):
    casimir = TanhCasimir(1.0, 0.6, 0.1)
    law = MetriplecticLaw(PAPER, casimir=casimir)
    omega = np.array(omega)
    momentum = PAPER.angular_momentum(omega)
    gain = casimir.derivative_float(float(momentum @ momentum))
    expected = MetriplecticLaw(PAPER, gain).torque(omega)
    np.testing.assert_allclose(law.torque(omega), expected, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(law.torque_floats(tuple(omega)), expected, rtol=1e-12,
                               atol=1e-14 * np.abs(expected).max())
    # relative to the size of the terms that cancel: |G'| ω² |L| |ω|
    scale = abs(gain) * (omega @ omega) * np.linalg.norm(momentum) * np.linalg.norm(omega)
    assert abs(law.torque(omega) @ omega) <= 1e-12 * scale


def test_non_constant_jacobian_is_the_numeric_one():
    law = MetriplecticLaw(PAPER, casimir=PolynomialCasimir((0.2, -0.5, 0.1)))
    momentum = np.array([0.7, -0.3, 0.4])
    h = 1e-6
    numeric = np.column_stack([
        (law.torque_of_momentum(momentum + h * e) - law.torque_of_momentum(momentum - h * e))
        / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(law.jacobian(momentum), numeric, rtol=1e-6, atol=1e-9)


def _run(law: MetriplecticLaw, momentum: np.ndarray, duration: float, dt: float = 0.05):
    field = law.field
    step = GaussLegendre()
    path = [momentum]
    for _ in range(int(round(duration / dt))):
        momentum = step.step(field, momentum, dt).y
        path.append(momentum)
    return np.array(path)


@pytest.mark.parametrize('casimir', [TanhCasimir(1.0, 0.6, 0.1),
                                     PolynomialCasimir((8.0 * 0.36, -8.0))],
                         ids=['tanh', 'polynomial'])
def test_falling_sign_change_drives_the_body_onto_its_polhode(casimir):
    law = MetriplecticLaw(PAPER, casimir=casimir)
    path = _run(law, L0, 200.0)
    norms = np.linalg.norm(path, axis=1)
    energy = PAPER.hamiltonian(path)
    assert abs(norms[-1] - 0.6) < 1e-6 * 0.6
    np.testing.assert_allclose(energy, H0, rtol=1e-10)  # τ·ω = 0: H conserved
    # |L|² falls monotonically from 1.02 (G' < 0 above L_ref²) and never overshoots
    assert np.all(np.diff(norms ** 2) <= 1e-12) and norms.min() > 0.6 * (1 - 1e-6)
    # the torque vanishes there: the end state moves as the torque-free body does
    assert np.linalg.norm(law.torque_of_momentum(path[-1])) < 1e-7
    free = _run(MetriplecticLaw(PAPER, 0.0), path[-1], 20.0)
    later = _run(law, path[-1], 20.0)
    np.testing.assert_allclose(later, free, atol=1e-7)
    # and it is not an axis: the polhode at |L| = 0.6 circles the major axis at an angle
    angles = np.degrees(PAPER.axis_angles(later))
    assert angles[:, 2].min() > 20.0 and angles[:, 0].min() > 20.0
    # from below the reference too
    below = _run(law, np.array([0.0, 0.05, 0.35]) * 1.0, 200.0)
    assert abs(np.linalg.norm(below[-1]) - 0.6) < 1e-5 * 0.6


def test_a_rising_sign_change_repels_the_norm_to_the_axes():
    law = MetriplecticLaw(PAPER, casimir=TanhCasimir(-1.0, 0.6, 0.1))
    energy = float(PAPER.hamiltonian(L0))
    above = _run(law, L0, 200.0)  # |L| = 1.01 > 0.6: pushed up to the major axis
    assert np.linalg.norm(above[-1]) == pytest.approx(math.sqrt(2 * energy * 10.0), rel=1e-6)
    start = np.array([0.55, 0.2, 0.1])  # just under 0.6: pushed down to the minor axis
    e = float(PAPER.hamiltonian(start))
    below = _run(law, start, 400.0)
    assert np.linalg.norm(below[-1]) == pytest.approx(math.sqrt(2 * e * 1.0), rel=1e-4)


def test_selected_sets_say_which_sign_change_attracts_or_repels():
    moments = [10.0, 5.0, 1.0]
    attract = selected_sets(TanhCasimir(1.0, 0.6, 0.1), H0, moments)
    assert [(s.kind, s.stability) for s in attract] == [
        ('minor axis', 'repelling'), ('polhode', 'attracting'), ('major axis', 'repelling')]
    assert attract[1].momentum_norm == pytest.approx(0.6)
    repel = selected_sets(TanhCasimir(-1.0, 0.6, 0.1), H0, moments)
    assert [s.stability for s in repel] == ['attracting', 'repelling', 'attracting']
    poly = selected_sets(PolynomialCasimir((0.72, -2.0)), H0, moments)
    assert [s.stability for s in poly] == ['repelling', 'attracting', 'repelling']
    assert poly[1].norm_sq == pytest.approx(0.36)
    # the constant form: only the axis its sign picks (eq. rigidbody.CMS.equilibrium)
    assert [s.stability for s in selected_sets(ConstantCasimir(0.1), H0, moments)] == [
        'repelling', 'attracting']
    assert [s.stability for s in selected_sets(ConstantCasimir(-0.1), H0, moments)] == [
        'attracting', 'repelling']
    # a reference outside [2H·I₃, 2H·I₁] selects no polhode: G' has one sign on the range
    assert [s.kind for s in selected_sets(TanhCasimir(1.0, 2.0, 0.1), H0, moments)] == [
        'minor axis', 'major axis']


def test_linear_rate_at_the_polhode_has_the_curvature_sign():
    # dδ/dt ≈ 2G''(L_ref²)|ω×L|² δ: a small deficit shrinks (G'' < 0) or grows (G'' > 0)
    for gain, shrinks in ((1.0, True), (-1.0, False)):
        law = MetriplecticLaw(PAPER, casimir=TanhCasimir(gain, 0.6, 0.1))
        start = np.array([0.45, 0.3, 0.25])
        start *= 0.6 * (1 + 1e-4) / np.linalg.norm(start)
        path = _run(law, start, 5.0)
        deficit = np.abs(np.linalg.norm(path, axis=1) ** 2 - 0.36)
        assert bool(deficit[-1] < deficit[0]) is shrinks


def test_free_energy_decreases_monotonically_with_paper_sign():
    for casimir in (TanhCasimir(1.0, 0.6, 0.1), ConstantCasimir(0.1), ConstantCasimir(-0.1)):
        law = MetriplecticLaw(PAPER, casimir=casimir)
        path = _run(law, L0, 100.0)
        zeta = free_energy_multiplier(casimir, PAPER.principal_moments)
        assert zeta < 0.0
        free = PAPER.hamiltonian(path) + zeta * casimir.value(np.sum(path ** 2, axis=1))
        assert np.all(np.diff(free) <= 1e-12) and free[-1] < free[0]
    # constant gain > 0: F = H − L²/(2I_max), zero on the major axis
    constant = ConstantCasimir(0.1)
    axis = np.array([1.0, 0.0, 0.0])
    assert float(PAPER.hamiltonian(axis) + free_energy_multiplier(constant, [10, 5, 1])
                 * constant.value(1.0)) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize(('kwargs', 'reason'), [
    ({'form': 'polynomial', 'coefficients': [0.1, math.nan]}, 'finite'),
    ({'form': 'polynomial', 'coefficients': []}, 'at least one'),
    ({'form': 'tanh', 'reference_momentum': 0.0}, '> 0'),
    ({'form': 'tanh', 'width': -0.1}, '> 0'),
    ({'form': 'tanh', 'width': math.inf}, 'finite'),
    ({'form': 'tanh', 'reference_momentum': 1e300}, 'L_ref² and 2·L_ref·w finite'),
    ({'form': 'tanh', 'reference_momentum': 1e-200, 'width': 1e-200}, 'finite and > 0'),
    ({'form': 'spline'}, 'one of constant, polynomial, tanh'),
])
def test_unusable_forms_are_refused_with_the_reason(kwargs, reason):
    form = kwargs.pop('form')
    with pytest.raises(ConfigError, match=reason):
        make_casimir(form, gain=0.1, **kwargs)


def test_polynomial_overflowing_on_reachable_range_is_refused():
    check_bounded(PolynomialCasimir((0.1, -1.0, 2.0)), 1e3, 1e2)  # finite: accepted
    with pytest.raises(ConfigError, match='unbounded on the reachable range'):
        check_bounded(PolynomialCasimir((0.0,) * 60 + (1.0,)), 1e3, 1e2)
    with pytest.raises(ConfigError, match='unbounded'):
        check_bounded(PolynomialCasimir((1e300, 1e300)), 1e3, 1e2)
    # through the controller parameters: |L| ≤ I_max·√3·max_angular_rate
    with pytest.raises(ConfigError, match='unbounded'):
        parse_parameters(controller_specs(), {'casimir': 'polynomial',
                                              'casimir_coefficients': [0.0] * 60 + [1.0]},
                         check=check_controller)
    values = parse_parameters(controller_specs(), {'casimir': 'polynomial',
                                                   'casimir_coefficients': [0.0] * 60 + [1.0],
                                                   'max_angular_rate': 1e-3},
                              check=check_controller)
    assert values['casimir_coefficients'][-1] == 1.0
    with pytest.raises(ConfigError, match='casimir_coefficients: must be finite'):
        parse_parameters(controller_specs(), {'casimir_coefficients': [math.inf]})


def test_tanh_casimir_diagnostics_report_gain_and_no_target():
    values = parse_parameters(controller_specs(), {'casimir': 'tanh', 'gain': 1.0,
                                                   'casimir_reference_momentum': 0.6},
                              check=check_controller)
    pipeline = ControllerCore.from_parameters(values)
    omega = (0.1, 0.02, 0.1)  # L = (1, .1, .1): |L|² = 1.02 > 0.36, 2kC' < 0
    reply = pipeline.on_sample(1, 'body', omega, now=0.0)
    expected = MetriplecticLaw(pipeline.inertia, math.tanh((0.36 - 1.02) / 0.12)).torque(omega)
    np.testing.assert_allclose(reply.torque, expected, rtol=1e-14)
    _, _, pairs = pipeline.diagnostics(1.0)
    report = dict(pairs)
    assert float(report["2kC'(L^2) [s]"]) == pytest.approx(math.tanh(-5.5), rel=1e-6)
    assert not any(key.startswith('alignment to') for key in report)
