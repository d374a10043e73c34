# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The vectorized campaign runner is the nodes' loop: batch of one = the scalar core path,
batch of N = N batches of one (bit for bit), and msm_graph's lockstep rows to 1e-9.

The scalar reference is :func:`msm_ros.campaign.scalar.run_case`: the nodes' own objects in a
loop without DDS (:class:`SimulatorCore` + :class:`ControllerCore`, as lockstep pairs them).
The rows through msm_graph are in test_campaign_scalar.py (both engines against the graph).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.campaign import batch
from msm_ros.campaign.batch import run_batch
from msm_ros.campaign.scalar import run_case
from msm_ros.campaign.schema import ALIGNED_DEG, RESULT_FIELDS, Case
from msm_ros.errors import ConfigError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque
from msm_ros.physics.plant import HeldTorqueField
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.limits import limit_norm, limit_norms
from msm_ros.servo.magnetorquer import MagnetorquerLaw
from msm_ros.servo.sensor import GyroModel, Mounting


def final_momentum(row: dict[str, float]) -> np.ndarray:
    return np.array([row['final_L1'], row['final_L2'], row['final_L3']])


def same_row(a: dict[str, float], b: dict[str, float]) -> bool:
    """Every field equal, bit for bit (NaN equal to NaN)."""
    return all(np.array_equal(a[name], b[name], equal_nan=True) for name in RESULT_FIELDS)


BASE = {'gain': 0.5, 'duration': 250.0}
OPTIONS = {
    'plain': Case(**BASE),
    'noise': Case(**BASE, gyro_noise_std=2e-3, seed=7),
    'bias': Case(**BASE, gyro_bias=(1e-3, -2e-3, 5e-4)),
    'mounting': Case(**BASE, mounting_error=(0.01, -0.02, 0.005)),
    'latency': Case(**BASE, latency=0.3),
    'torque_limit': Case(**BASE, torque_limit=2e-3),
    'hold': Case(**BASE, energy_conserving_hold=True, control_period=0.2, dt=0.05),
    'magnetorquer': Case(**BASE, actuation='magnetorquer'),
    'magnetorquer_hold_limit': Case(**BASE, actuation='magnetorquer', dipole_limit=50.0,
                                    energy_conserving_hold=True),
    'model_inertia_minor_axis': Case(gain=-0.5, duration=250.0, model_inertia=(11.0, 5.0, 0.9),
                                     initial_angular_momentum=(0.1, 0.1, 1.0)),
}


@pytest.mark.parametrize('case', OPTIONS.values(), ids=OPTIONS.keys())
def test_a_batch_of_one_ends_where_the_scalar_core_path_ends(case):
    batch, = run_batch([case])
    scalar = run_case(case)
    reference = final_momentum(scalar)
    assert np.max(np.abs(final_momentum(batch) - reference)) <= 1e-12 * np.linalg.norm(
        reference)
    assert batch['steps'] == scalar['steps'] == round(case.duration / case.control_period)
    assert batch['time_to_aligned'] == scalar['time_to_aligned']  # a number: it aligned
    assert batch['aligned'] == scalar['aligned'] == 1.0
    assert batch['final_alignment_deg'] == pytest.approx(scalar['final_alignment_deg'],
                                                         rel=1e-9, abs=1e-12)
    assert batch['relative_energy_drift'] == pytest.approx(scalar['relative_energy_drift'],
                                                           rel=1e-9, abs=1e-14)
    for name in ('peak_torque', 'predicted_decay_rate'):
        assert batch[name] == pytest.approx(scalar[name], rel=1e-12), name
    assert (math.isnan(batch['peak_dipole']) if case.actuation == 'wrench'
            else batch['peak_dipole'] == pytest.approx(scalar['peak_dipole'], rel=1e-12))


def test_batch_of_one_without_hold_is_scalar_bit_for_bit():
    for name in ('plain', 'noise', 'bias', 'mounting', 'latency', 'torque_limit',
                 'magnetorquer', 'model_inertia_minor_axis'):
        batch, = run_batch([OPTIONS[name]])
        assert final_momentum(batch).tolist() == final_momentum(run_case(OPTIONS[name])
                                                                ).tolist(), name


MIXED = [Case(gain=0.3, duration=30.0),
         Case(gain=-0.2, duration=12.3, gyro_noise_std=1e-3, seed=1),
         Case(gain=0.3, duration=30.0, gyro_noise_std=1e-3, seed=2, mounting_error=(0, .02, 0)),
         Case(gain=0.1, duration=20.0, control_period=0.2, dt=0.05, torque_limit=1e-3),
         Case(gain=0.3, duration=25.0, energy_conserving_hold=True, gyro_bias=(1e-3, 0, 0)),
         Case(gain=0.3, duration=30.0, actuation='magnetorquer', dipole_limit=0.2),
         Case(gain=0.3, duration=15.0, latency=0.2, initial_angular_momentum=(0.2, 1.0, 0.1)),
         Case(gain=0.0, duration=10.0)]


def test_a_batch_of_n_is_n_batches_of_one_bit_for_bit():
    together = run_batch(MIXED)
    for case, row in zip(MIXED, together, strict=True):
        alone, = run_batch([case])
        assert same_row(row, alone), case
    # any partition, any order: the same rows
    halves = run_batch(MIXED[5:]) + run_batch(MIXED[:5])
    assert all(same_row(a, b) for a, b in zip(together, halves[3:] + halves[:3], strict=True))


def test_a_large_batch_split_into_small_ones_gives_the_same_bits():
    """B = 150 takes the column paths of the batch functions (> 64 rows), 10 rows the
    small-array ones: the same operations in the same order."""
    rng = np.random.default_rng(8)
    cases = [Case(gain=float(g), duration=3.0, initial_angular_momentum=tuple(m.tolist()),
                  inertia=tuple(i.tolist()), gyro_noise_std=1e-3 * (b % 2), seed=b,
                  torque_limit=2e-3 * (b % 3 == 0))
             for b, (g, m, i) in enumerate(zip(rng.uniform(-0.5, 0.5, 150),
                                               rng.normal(size=(150, 3)),
                                               rng.uniform(1.0, 10.0, (150, 3)), strict=True))]
    together = run_batch(cases)
    pieces = [row for start in range(0, 150, 10) for row in run_batch(cases[start:start + 10])]
    assert all(same_row(a, b) for a, b in zip(together, pieces, strict=True))


def test_bodies_of_a_group_stop_at_their_own_durations():
    long, short = Case(gain=0.3, duration=30.0), Case(gain=0.3, duration=12.3)
    rows = run_batch([long, short])
    assert [row['steps'] for row in rows] == [300.0, 123.0]
    assert final_momentum(rows[1]).tolist() == final_momentum(run_case(short)).tolist()


def test_a_zero_gain_has_no_target_and_no_settling_time():
    free, = run_batch([Case(gain=0.0, duration=10.0)])
    assert math.isnan(free['final_alignment_deg']) and free['aligned'] == 0.0
    assert math.isnan(free['time_to_aligned']) and math.isnan(free['predicted_decay_rate'])
    assert free['peak_torque'] == 0.0 and abs(free['relative_energy_drift']) < 1e-14


def test_a_body_that_never_aligns_has_no_settling_time():
    _, slow = run_batch([Case(gain=0.0, duration=10.0), Case(gain=0.01, duration=10.0)])
    assert slow['final_alignment_deg'] > ALIGNED_DEG and math.isnan(slow['time_to_aligned'])


@pytest.mark.parametrize('field, value, words', [
    ('control_period', -0.1, 'control_period'),
    ('duration', 0.0, 'duration'),
    ('inertia', (10.0, -5.0, 1.0), 'inertia'),
    ('model_inertia', (10.0, 5.0), 'model_inertia'),
    ('inertia', (10.0, 5.0), 'inertia'),
    ('gyro_bias', None, 'gyro_bias'),
    ('mounting_error', (0.0, 0.0, None), 'mounting_error'),
    ('initial_angular_momentum', 1.0, 'initial_angular_momentum'),
    ('gyro_noise_std', -1.0, 'gyro_noise_std'),
    ('actuation', 'motors', 'actuation'),
    ('seed', -3, 'seed'),
])
def test_case_a_campaign_cannot_run_is_refused_naming_field(field, value, words):
    with pytest.raises(ConfigError, match=f'field {words} '):
        run_batch([Case(), Case(**{field: value})])


@pytest.mark.parametrize('field, value, words', [
    ('control_period', -0.1, 'control_period'),
    ('latency', math.nan, 'latency'),
    ('initial_angular_momentum', (1.0, math.inf, 0.0), 'initial_angular_momentum'),
    ('model_inertia', (10.0, 0.0, 1.0), 'model_inertia'),
    ('gain', '0.1', 'gain'),
    ('seed', 1.0, 'seed'),
])
def test_the_array_check_passes_what_check_case_passes_and_nothing_else(field, value, words):
    """The cases' columns run the whole campaign's check at once; ``check_case`` names."""
    good = [Case(), Case(actuation='magnetorquer', dipole_limit=0.5, seed=2**70),
            Case(model_inertia=(9.0, 5.0, 1.5), latency=0.2, energy_conserving_hold=True,
                 gyro_noise_std=1e-4, torque_limit=1e-3, mounting_error=(0.0, 1e-2, 0.0))]
    assert batch._Columns.read(good).runnable
    cases = [*good, Case(**{field: value})]
    assert not batch._Columns.read(cases).runnable
    with pytest.raises(ConfigError, match=f'field {words} '):
        run_batch(cases)


def test_a_limit_of_the_other_actuation_is_refused_not_ignored():
    with pytest.raises(ConfigError, match=r'torque_limit.*magnetorquer'):
        run_batch([Case(actuation='magnetorquer', torque_limit=0.1)])
    with pytest.raises(ConfigError, match=r'dipole_limit.*magnetorquer only'):
        run_batch([Case(dipole_limit=1.0)])


# -- the core's batch paths, row by row against one body's ---------------------------------
RNG = np.random.default_rng(5)
MOMENTS = np.array([10.0, 5.0, 1.0]) * RNG.uniform(0.8, 1.2, (16, 3))
OMEGA = 0.3 * RNG.normal(size=(16, 3))
BATCH = InertiaTensor.principal(MOMENTS)
ONE = [InertiaTensor.from_values(m) for m in MOMENTS]


def test_batch_norm_limit_scales_the_rows_one_body_would():
    torque = RNG.normal(size=(16, 3))
    limits = np.where(np.arange(16) % 3 == 0, 0.0, RNG.uniform(0.5, 2.0, 16))
    limited, saturated = limit_norms(torque, limits)
    for b in range(16):
        one, hit = limit_norm(torque[b], float(limits[b]))
        assert limited[b].tolist() == one.tolist() and saturated[b] == hit


def test_batch_gyro_block_draws_report_each_body_s_gyro():
    quats = Rotation.from_rotvec(0.05 * RNG.normal(size=(16, 3))).as_quat()
    bias = 1e-3 * RNG.normal(size=(16, 3))
    batch = GyroModel(Mounting.from_quaternions(quats), bias=bias)
    gyros = [GyroModel(Mounting.from_quaternion(quats[b]), noise_std=1e-3, bias=bias[b],
                       rng=np.random.default_rng(b)) for b in range(16)]
    blocks = [np.random.default_rng(b).normal(0.0, 1e-3, (4, 3)) for b in range(16)]
    for k in range(4):  # one block of 4 draws = 4 successive draws of 3
        measured = batch.corrupt(OMEGA, np.array([block[k] for block in blocks]))
        assert measured.tolist() == [gyro.measure(OMEGA[b]).tolist()
                                     for b, gyro in enumerate(gyros)]
    mounting = Mounting.from_quaternions(quats)
    assert np.allclose(mounting.to_body(mounting.to_sensor(OMEGA)), OMEGA, rtol=0.0, atol=1e-15)
    assert not np.allclose(mounting.to_sensor(OMEGA), OMEGA, rtol=0.0, atol=1e-3)


def test_batch_energy_conserving_hold_is_each_body_s():
    gains = RNG.uniform(-0.5, 0.5, 16)
    torque = MetriplecticLaw(BATCH, gains).torque(OMEGA)
    momentum = BATCH.angular_momentum(OMEGA)
    held = energy_conserving_torque(momentum, torque, BATCH, 0.2, 0.05)
    for b in range(16):
        one = energy_conserving_torque(momentum[b], torque[b], ONE[b], 0.2, 0.05)
        assert np.max(np.abs(held[b] - one)) <= 1e-14 * np.max(np.abs(one))
    zero = energy_conserving_torque(momentum, np.zeros((16, 3)), BATCH, 0.2, 0.05)
    assert not np.any(zero)


def test_the_batch_magnetorquer_commands_each_body_s_dipole():
    gains = RNG.uniform(0.05, 0.5, 16)
    field = 3e-5 * RNG.normal(size=(16, 3))
    field[3] = 2.0 * OMEGA[3]  # B ∥ ω: no workless torque, a zero command
    law = MagnetorquerLaw(MetriplecticLaw(BATCH, gains))
    dipole, torque = law.command_batch(OMEGA, field, dipole_limit=0.3)
    held, _ = law.held_command_batch(OMEGA, field, period=0.1, max_step=0.1, dipole_limit=0.3)
    for b in range(16):
        one = MagnetorquerLaw(MetriplecticLaw(ONE[b], float(gains[b])), 0.3)
        command = one.command(OMEGA[b], field[b])
        assert dipole[b].tolist() == command.dipole.tolist()
        assert torque[b].tolist() == command.torque.tolist()
        hold = one.held_command(OMEGA[b], field[b], period=0.1, max_step=0.1)
        assert np.allclose(held[b], hold.dipole, rtol=1e-12, atol=0.0)
    assert not np.any(dipole[3]) and not np.any(held[3])


def test_the_batch_held_torque_field_hands_one_body_to_newton():
    field = HeldTorqueField(BATCH, 1e-3 * RNG.normal(size=(16, 3)))
    one = field.body(4)
    assert one.inertia.principal_moments.tolist() == sorted(MOMENTS[4].tolist())
    assert one(np.ones(3)).tolist() == field(np.ones((16, 3)))[4].tolist()


# -- msm_graph in lockstep ------------------------------------------------------------------
