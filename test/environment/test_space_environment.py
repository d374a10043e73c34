# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's orbit and field: the defaults unchanged, the orbit table against direct
evaluation, start-up refusals with the line and the reason, and a decay mid-run that stops
the orbit cleanly (no field torque, no imu/mag sample, never a NaN)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msm_ros.environment.geomagnetic import DipoleOrbitField, rotate_inverse
from msm_ros.environment.orbit import ISS_LIKE_TLE, TleOrbit
from msm_ros.environment.orbit_table import OrbitTable
from msm_ros.errors import ConfigError
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from support.space import decaying_tle


def _core(**overrides) -> SimulatorCore:
    return SimulatorCore(parse_parameters(simulator_specs(), overrides), lockstep=True)


def test_default_field_is_the_circular_dipole_bit_for_bit():
    core = _core(actuation='magnetorquer')
    for _ in range(20):
        time = core.sim_ns / 1e9
        field = core.measure_field()
        expected = rotate_inverse(core.plant.quaternion,
                                  DipoleOrbitField().inertial(time).tolist())
        assert field == expected
        core.step((1e-4, -2e-4, 3e-5))


def test_default_step_is_the_plant_step_bit_for_bit():
    core = _core()
    reference = _core().plant
    for k in range(30):
        torque = (1e-3 * math.sin(k), 2e-3, -1e-3)
        core.step(torque)
        reference.advance(torque, 0.1)
    assert core.plant.momentum.tolist() == reference.momentum.tolist()
    assert core.plant.quaternion == reference.quaternion


@pytest.mark.parametrize('field_model', ['igrf', 'dipole'])
def test_orbit_table_matches_direct_evaluation(field_model):
    orbit = TleOrbit(ISS_LIKE_TLE)
    table = OrbitTable(orbit, field_model, DipoleOrbitField(), orbit.start)
    times = np.sort(np.random.default_rng(1).uniform(0.0, 13000.0, 200))  # three blocks
    rows = np.array([np.hstack(table.state(t)) for t in times])
    position, field, _ = OrbitTable(orbit, field_model, DipoleOrbitField(), orbit.start
                                    ).knots(times)
    assert np.max(np.linalg.norm(rows[:, :3] - position, axis=1)) < 0.01  # m
    assert np.max(np.linalg.norm(rows[:, 3:] - field, axis=1)) < 0.05e-9  # T


def test_igrf_field_on_the_tle_orbit_has_leo_strength():
    core = _core(actuation='magnetorquer', orbit='tle', tle=list(ISS_LIKE_TLE),
                 field_model='igrf')
    strengths = []
    for _ in range(60):
        strengths.append(math.hypot(*core.measure_field()))
        core.plant.time += 100.0  # jump along the orbit (the attitude does not change |B|)
        core.sim_ns += 100_000_000_000
    assert min(strengths) > 1.8e-5 and max(strengths) < 5.5e-5


@pytest.mark.parametrize('overrides, reason', [
    ({'orbit': 'tle', 'tle': [ISS_LIKE_TLE[0]]}, 'needs the two lines'),
    ({'orbit': 'tle', 'tle': [ISS_LIKE_TLE[0], ISS_LIKE_TLE[1][:-1] + '0']}, 'checksum'),
    ({'orbit': 'tle', 'tle': list(ISS_LIKE_TLE), 'epoch': '2025-02-30T00:00:00Z'},
     'epoch: .* is no ISO 8601 date'),
    ({'field_model': 'igrf', 'epoch': '2031-01-01T00:00:00Z'},
     'outside the IGRF-14 validity'),
])
def test_bad_space_input_is_refused_at_start_up(overrides, reason):
    with pytest.raises(ConfigError, match=reason):
        _core(actuation='magnetorquer', **overrides)


def test_decay_mid_run_stops_the_orbit_cleanly():
    core = _core(actuation='magnetorquer', orbit='tle', tle=list(decaying_tle()),
                 control_period=10.0, dt=10.0)
    assert core.orbit_stopped is None
    samples = []
    while core.sim_ns < 40_000 * 10 ** 9:  # decays at ~430 min
        field = core.measure_field()
        if field is not None:
            samples.append(field)
        core.take_dipole('body', (0.1, 0.0, 0.0))
        core.step(core.held_torque())
    assert 'decayed' in core.orbit_stopped
    assert core.true_field == (0.0, 0.0, 0.0) and core.held_torque() == (0.0, 0.0, 0.0)
    assert core.measure_field() is None
    assert np.all(np.isfinite(samples)) and np.all(np.isfinite(core.plant.momentum))
    assert 2400 <= len(samples) <= 2700  # every 10 s until the decay (~430 min)


def test_disturbances_need_no_magnetorquer():
    core = _core(gravity_gradient=True, residual_dipole=[1.0, 0.0, 0.0])
    free = _core().plant
    for _ in range(10):
        core.step((0.0, 0.0, 0.0))
        free.advance((0.0, 0.0, 0.0), 0.1)
    assert not np.allclose(core.plant.momentum, free.momentum, rtol=0.0, atol=1e-12)


def test_an_epoch_after_the_decay_is_refused_at_start_up():
    with pytest.raises(ConfigError, match=r'SGP4 refuses the orbit at the epoch.*decayed'):
        _core(actuation='magnetorquer', orbit='tle', tle=list(decaying_tle()),
              epoch='2006-06-19T14:00:00Z')  # 27260 s: SGP4 error 6 from 25360 s
