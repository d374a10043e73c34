# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Magnetorquer projection of the MSM torque and B-dot (pure): identities, limits, degenerate
fields, and closed loops of the pure plant in a dipole field (converging and not)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from msm_ros.environment.geomagnetic import DipoleOrbitField, rotate_inverse
from msm_ros.errors import ConfigError
from msm_ros.law.convergence import alignment_angles, casimir_deficit
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import hold_integral
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.magnetorquer import (
    BDot,
    MagnetorquerLaw,
    casimir_rate_ratio,
    dipole_for,
    dipole_torque,
    limit_dipole,
    workless_magnetic_torque,
)

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
component = st.floats(-3.0, 3.0).map(lambda v: round(v, 6))
vectors = st.lists(component, min_size=3, max_size=3).map(np.array)
gains = st.sampled_from([0.1, -0.1, 2.0, -0.5])


@settings(max_examples=300, deadline=None)
@given(omega=vectors, field=vectors, gain=gains)
def test_projected_torque_is_workless_normal_to_b_and_m_cross_b(omega, field, gain):
    field = 3e-5 * field
    line = np.cross(field, omega)
    assume(np.linalg.norm(line) > 1e-3 * np.linalg.norm(field) * np.linalg.norm(omega))
    law = MetriplecticLaw(SIGMA, gain)
    momentum = SIGMA.angular_momentum(omega)
    torque = law.torque(omega)
    projected, reason = workless_magnetic_torque(torque, field, omega)
    assert reason is None
    scale = np.linalg.norm(torque) + 1e-300
    assert abs(projected @ omega) <= 1e-12 * scale * np.linalg.norm(omega)
    assert abs(projected @ field) <= 1e-12 * scale * np.linalg.norm(field)
    np.testing.assert_allclose(np.cross(dipole_for(projected, field), field), projected,
                               rtol=0.0, atol=1e-12 * scale)
    # L·τ_m = g ω² [L·(B×ω)]²/|B×ω|²: just ω², with the sign of the gain
    expected = gain * (omega @ omega) * (momentum @ line) ** 2 / (line @ line)
    rate = float(momentum @ projected)
    unconstrained = gain * float(np.sum(np.cross(omega, momentum) ** 2))  # L·τ_servo = g|ω×L|²
    assert rate == pytest.approx(expected, rel=1e-9, abs=1e-15 * abs(gain))
    assert rate * gain >= 0.0
    # and it is the unconstrained Casimir rate times sin²ψ
    ratio = casimir_rate_ratio(momentum, field, omega)
    if math.isnan(ratio):  # an equilibrium, L ∥ ω: neither law moves the Casimir
        assert abs(rate) <= 1e-15 and np.linalg.norm(torque) <= 1e-12 * np.linalg.norm(momentum)
    else:
        assert rate == pytest.approx(ratio * unconstrained, rel=1e-9, abs=1e-15)
        assert 0.0 <= ratio <= 1.0 + 1e-12


def test_the_controller_command_is_the_dipole_of_the_projection():
    law = MetriplecticLaw(SIGMA, 0.1)
    omega, field = np.array([0.1, 0.05, -0.08]), np.array([1e-5, 2e-5, -3e-5])
    command = MagnetorquerLaw(law).command(omega, field)
    projected, _ = workless_magnetic_torque(law.torque(omega), field, omega)
    np.testing.assert_allclose(command.torque, projected, rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(command.dipole, dipole_for(projected, field), rtol=1e-12)
    assert abs(command.dipole @ field) < 1e-12 * np.linalg.norm(command.dipole) * 3e-5
    assert command.reason is None and command.scale == 1.0


def test_dipole_limit_scales_rods_by_one_factor_workless():
    law = MetriplecticLaw(SIGMA, 0.1)
    omega, field = np.array([0.1, 0.05, -0.08]), np.array([1e-5, 2e-5, -3e-5])
    free = MagnetorquerLaw(law).command(omega, field)
    limit = 0.3 * float(np.max(np.abs(free.dipole)))
    limited = MagnetorquerLaw(law, dipole_limit=limit).command(omega, field)
    assert limited.limited and limited.scale == pytest.approx(0.3, rel=1e-12)
    assert float(np.max(np.abs(limited.dipole))) == pytest.approx(limit, rel=1e-12)
    np.testing.assert_allclose(limited.dipole, 0.3 * free.dipole, rtol=1e-12)
    assert abs(limited.torque @ omega) < 1e-15 * np.linalg.norm(limited.torque)
    per_axis, scale = limit_dipole(np.array([4.0, -1.0, 1.0]), (2.0, 10.0, 0.0))  # z unlimited
    np.testing.assert_allclose(per_axis, [2.0, -0.5, 0.5])
    assert scale == 0.5


@pytest.mark.parametrize('omega, field, match', [
    ([0.1, 0.0, 0.0], [2e-5, 1e-12, 0.0], 'field parallel to omega'),
    ([0.1, 0.2, 0.0], [0.0, 0.0, 0.0], 'zero magnetic field'),
    ([0.1, 0.2, 0.0], [1e-5, math.nan, 0.0], 'non-finite or malformed field'),
    ([math.inf, 0.2, 0.0], [1e-5, 0.0, 0.0], 'non-finite or malformed omega'),
    ([0.1, 0.2, 0.0], [1e-5, 0.0], 'non-finite or malformed field'),
])
def test_degenerate_or_bad_sample_gives_zero_dipole_and_reason(omega, field, match):
    command = MagnetorquerLaw(MetriplecticLaw(SIGMA, 0.1)).command(omega, field)
    assert match in command.reason
    np.testing.assert_array_equal(command.dipole, np.zeros(3))
    np.testing.assert_array_equal(command.torque, np.zeros(3))


def test_nearly_parallel_beyond_the_tolerance_is_still_commanded():
    law = MagnetorquerLaw(MetriplecticLaw(SIGMA, 0.1), parallel_tolerance=1e-6)
    command = law.command([0.1, 0.02, 0.01], [2e-5, 0.4e-5, 0.2e-5 + 1e-10])
    assert command.reason is None and np.all(np.isfinite(command.dipole))


@pytest.mark.parametrize('kwargs, match', [
    ({'dipole_limit': -1.0}, 'dipole_limit must be finite and >= 0'),
    ({'dipole_limit': (1.0, math.nan, 1.0)}, 'dipole_limit'),
    ({'parallel_tolerance': 1.0}, r'parallel_tolerance must lie in \[0, 1\)'),
])
def test_bad_magnetorquer_options_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        MagnetorquerLaw(MetriplecticLaw(SIGMA, 0.1), **kwargs)
    if 'dipole_limit' in kwargs:
        with pytest.raises(ConfigError, match=match):
            BDot(1e6, **kwargs)


def test_bdot_is_minus_k_finite_difference_after_two_samples():
    bdot = BDot(2e6, dipole_limit=0.0)
    assert bdot.command([1e-5, 0.0, 0.0], 0.0).reason == 'no field derivative yet'
    assert bdot.command([1e-5, 0.0, 0.0], 0.0).reason == 'no field derivative yet'  # dt = 0
    command = bdot.command([1e-5, 1e-7, 0.0], 0.1)
    np.testing.assert_allclose(command.dipole, [0.0, -2e6 * 1e-6, 0.0], rtol=1e-12)
    np.testing.assert_allclose(command.torque, dipole_torque(command.dipole, [1e-5, 1e-7, 0.0]))
    assert 'non-finite' in bdot.command([math.nan, 0.0, 0.0], 0.2).reason
    with pytest.raises(ConfigError, match='bdot gain'):
        BDot(0.0)


# --- closed loops: the pure plant, the law and a field, no DDS -------------------------------

PERIOD = 0.1
LEO = DipoleOrbitField()
EQUATORIAL = DipoleOrbitField(inclination=0.0, dipole_tilt=0.0)  # B constant, ∥ Earth's axis


def attitude_taking(body_vector, inertial_vector):
    """The unit quaternion (x, y, z, w) of a rotation body → inertial taking one onto the other."""
    rotation, _ = Rotation.align_vectors([inertial_vector], [body_vector])
    return tuple(rotation.as_quat().tolist())


def run(gain, initial, field, duration, *, quaternion=(0.0, 0.0, 0.0, 1.0), bdot=None,
        substeps=1, period=PERIOD, held=False, dipole_limit=0.0):
    """Sample ω and B_body, command m, hold m for PERIOD; the plant applies τ = m × B_true,
    re-evaluated ``substeps`` times per period as the body turns in the field. ``held``: the
    energy-conserving hold (m × B ⊥ W), predicted with the plant's own step."""
    law = MagnetorquerLaw(MetriplecticLaw(SIGMA, gain), dipole_limit)
    plant = RigidBodyPlant(SIGMA, np.array(initial, dtype=float), period, quaternion=quaternion)
    times, momenta, inertial = [0.0], [plant.momentum], [plant.attitude.apply(plant.momentum)]
    for _ in range(int(round(duration / period))):
        true_field = np.array(rotate_inverse(plant.quaternion, field.inertial(plant.time)))
        if bdot is not None:
            command = bdot.command(true_field, plant.time)
        elif held:
            command = law.held_command(plant.angular_velocity, true_field, period=period,
                                       max_step=period)
        else:
            command = law.command(plant.angular_velocity, true_field)
        for _ in range(substeps):
            plant.advance(dipole_torque(command.dipole, true_field), period / substeps)
            true_field = np.array(rotate_inverse(plant.quaternion, field.inertial(plant.time)))
        times.append(plant.time)
        momenta.append(plant.momentum)
        inertial.append(plant.attitude.apply(plant.momentum))
    momenta = np.array(momenta)
    energy = SIGMA.hamiltonian(momenta)
    return {'plant': plant, 'times': np.array(times), 'momenta': momenta,
            'inertial': np.array(inertial), 'energy': energy,
            'drift': float(np.max(np.abs(energy / energy[0] - 1.0)))}


def unconstrained(gain, initial, duration):
    """The same held law without the magnetic constraint: momenta and max |H/H₀ − 1|."""
    law = MetriplecticLaw(SIGMA, gain)
    plant = RigidBodyPlant(SIGMA, np.array(initial, dtype=float), PERIOD)
    momenta = [plant.momentum]
    for _ in range(int(round(duration / PERIOD))):
        plant.advance(law.torque(plant.angular_velocity), PERIOD)
        momenta.append(plant.momentum)
    energy = SIGMA.hamiltonian(np.array(momenta))
    return np.array(momenta), float(np.max(np.abs(energy / energy[0] - 1.0)))


def decay_rate(momenta, axis):
    """Least-squares r (1/s) of the Casimir deficit |δ| ∝ exp(−r t) in the linear regime
    (1e-10 ≤ |δ| ≤ 1e-3, after the last sample above 1e-3)."""
    size = np.abs(casimir_deficit(momenta, SIGMA, axis))
    times = PERIOD * np.arange(size.size)
    mask = (times > times[np.flatnonzero(size > 1e-3)[-1]]) & (size >= 1e-10)
    return -np.polyfit(times[mask], np.log(size[mask]), 1)[0]


def test_leo_law_reaches_minor_axis_at_half_the_free_rate():
    # the paper's case 11-12: 2kC' = -0.1, L(0) = (0.1, 0.1, 1), 500 km at 51.6°
    gain, initial = -0.1, (0.1, 0.1, 1.0)
    result = run(gain, initial, LEO, 300.0)
    angle = np.degrees(alignment_angles(result['momenta'][-1], SIGMA, 0))
    assert angle < 0.01
    # H is kept up to the zero-order-hold error, which the plant's leading-order estimate
    # Σ ½h² τ·ω̇ accounts for; the drift stays of the unconstrained held law's order
    plant = result['plant']
    assert abs(plant.energy - plant.initial_energy - plant.work_estimate) \
        < 0.1 * abs(plant.work_estimate)
    free, free_drift = unconstrained(gain, initial, 300.0)
    assert result['drift'] < 5.0 * free_drift
    ratio = decay_rate(result['momenta'], 0) / decay_rate(free, 0)
    assert 0.45 < ratio < 0.55  # sin²ψ averages ½ near the axis


@pytest.mark.parametrize('dipole_limit', [0.0, 2.0])
@pytest.mark.parametrize('gain, initial, axis', [(-0.1, (0.1, 0.1, 1.0), 0),
                                                 (0.1, (1.0, 0.1, 0.1), 2)])
def test_hold_dipole_does_no_work_over_each_hold_on_the_plant(gain, initial, axis, dipole_limit):
    # the plain hold drifts by ½h² τ·ω̇ per period; held ⊥ W with the plant's own step the
    # change of H per period is round-off, and the Casimir still moves with the gain's sign
    plain = run(gain, initial, LEO, 200.0, dipole_limit=dipole_limit)
    held = run(gain, initial, LEO, 200.0, held=True, dipole_limit=dipole_limit)
    energy = held['energy']
    assert np.max(np.abs(np.diff(energy))) <= 1e-14 * energy[0]
    assert held['drift'] < 1e-3 * plain['drift']
    casimir = np.sum(held['momenta'] ** 2, axis=1)
    # with the gain's sign up to O(h) backsteps (the plain sampled law has them too),
    # 1e-7 of |L|² at most against a net change of order |L|²
    backsteps = -np.minimum(gain * np.diff(casimir), 0.0) / abs(gain)
    assert np.max(backsteps) <= 1e-7 * casimir[0]
    assert gain * (casimir[-1] - casimir[0]) > 1e3 * np.sum(backsteps) * abs(gain)
    # and the attitude follows the plain hold's to O(h) (slower when the dipole limit binds)
    angle = float(np.degrees(alignment_angles(held['momenta'][-1], SIGMA, axis)))
    plain_angle = float(np.degrees(alignment_angles(plain['momenta'][-1], SIGMA, axis)))
    assert abs(angle - plain_angle) <= 1e-3 * plain_angle


def test_held_dipole_is_normal_to_b_torque_to_hold_integral():
    law = MagnetorquerLaw(MetriplecticLaw(SIGMA, -0.1), 0.5)
    omega, field = np.array([0.1, 0.05, -0.8]), np.array([1e-5, 2e-5, -3e-5])
    command = law.held_command(omega, field, period=0.5, max_step=0.05)
    window = hold_integral(SIGMA.angular_momentum(omega), command.torque, SIGMA, 0.5, 0.05)
    size = np.linalg.norm(command.torque)
    assert size > 0.0 and command.limited
    assert abs(command.torque @ window) <= 1e-12 * size * np.linalg.norm(window)
    assert abs(command.dipole @ field) <= 1e-12 * np.linalg.norm(command.dipole) * 4e-5
    np.testing.assert_allclose(dipole_torque(command.dipole, field), command.torque,
                               rtol=0.0, atol=1e-15 * size)
    # and it differs from the plain command (⊥ ω), which does work over the hold
    plain = law.command(omega, field)
    assert abs(plain.torque @ window) > 1e3 * abs(command.torque @ window)


def test_case_1_aligns_over_two_orbits_and_keeps_h():
    # the paper's slowest positive case, 2 × 5668 s of a 500 km, 51.6° orbit, 0.5 s period
    result = run(0.1, (1.0, 0.1, 0.1), LEO, 2.0 * LEO.period, period=0.5)
    angles = np.degrees(alignment_angles(result['momenta'], SIGMA, 2))
    times = result['times']
    assert np.all(angles[times > 3000.0] < 0.01)  # after half an orbit, aligned for good
    assert result['drift'] < 1e-3
    norm = np.linalg.norm(result['momenta'][-1])
    target = math.sqrt(2.0 * result['energy'][-1] * SIGMA.principal_moments[2])
    assert abs(norm / target - 1.0) < 1e-9


def test_field_in_the_orbit_plane_still_aligns_the_body():
    polar = DipoleOrbitField(inclination=math.pi / 2, dipole_tilt=0.0)  # B in the x-z plane
    initial = (0.1, 0.1, 1.0)
    result = run(0.1, initial, polar, 600.0,
                 quaternion=attitude_taking(initial, (0.0, 0.0, 1.0)))
    assert np.degrees(alignment_angles(result['momenta'][-1], SIGMA, 2)) < 0.01


def test_constant_field_keeps_l_along_b_blocking_minor_axis():
    # equatorial orbit of an untilted dipole: B constant along z; L(0) = (1, .1, .1) is put
    # 10° off z, so |L·B̂| = 0.995 > √(2H·I_min) = 0.335: the minor axis cannot be reached
    initial = (1.0, 0.1, 0.1)
    tilted = (math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0)))
    result = run(-0.1, initial, EQUATORIAL, 1000.0, substeps=5,
                 quaternion=attitude_taking(initial, tilted))
    along_b = result['inertial'][:, 2]
    np.testing.assert_allclose(along_b, along_b[0], rtol=1e-4)
    norms = np.linalg.norm(result['momenta'], axis=1)
    assert np.all(norms >= along_b[0] * (1 - 1e-4))
    assert np.all(np.diff(norms) <= 1e-9)  # |L| moves the gain's way only (to the hold error)
    assert np.degrees(alignment_angles(result['momenta'][-1], SIGMA, 0)) > 80.0
    assert norms[-1] - along_b[-1] < 0.25 * (norms[0] - along_b[0])  # L drawn onto B
    assert result['drift'] < 1e-3


def test_inclined_orbit_sheds_momentum_a_constant_b_locks():
    initial = (1.0, 0.1, 0.1)
    result = run(-0.1, initial, LEO, 1000.0,
                 quaternion=attitude_taking(initial, (0.0, 0.0, 1.0)))
    assert np.linalg.norm(result['momenta'][-1]) < 0.9 * abs(result['inertial'][0, 2])


def test_positive_gain_constant_b_along_l_does_not_hold_body():
    # L ∥ B is stationary but repelling for a positive gain: start 1° off it
    initial = (0.1, 0.1, 1.0)
    tilted = (math.sin(math.radians(1.0)), 0.0, math.cos(math.radians(1.0)))
    result = run(0.1, initial, EQUATORIAL, 500.0, substeps=5,
                 quaternion=attitude_taking(initial, tilted))
    # L·B̂ kept up to the hold error: m is held while the body spins at up to 1 rad/s
    np.testing.assert_allclose(result['inertial'][:, 2], result['inertial'][0, 2], rtol=1e-2)
    assert np.degrees(alignment_angles(result['momenta'][-1], SIGMA, 2)) < 0.1


def test_bdot_dissipates_energy_where_the_msm_keeps_it():
    initial = (0.1, 0.1, 1.0)
    bdot = run(0.1, initial, LEO, 300.0, bdot=BDot(1e7))
    msm = run(0.1, initial, LEO, 300.0)
    assert bdot['energy'][-1] < 0.5 * bdot['energy'][0]
    assert np.max(bdot['energy']) <= bdot['energy'][0] * (1 + 1e-9)
    assert msm['drift'] < 1e-2
    assert np.linalg.norm(msm['momenta'][-1]) > np.linalg.norm(msm['momenta'][0])
