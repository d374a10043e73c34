# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The campaign SPEC: deterministic expansion into cases, and one clear error per bad SPEC."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.campaign.schema import Case
from msm_ros.campaign.spec import expand, load_spec, spec_digest
from msm_ros.errors import ConfigError

GRID = {'seed': 11, 'samples': 3, 'repeats': 2, 'base': {'duration': 50.0},
        'grid': {'gain': [0.1, 0.2], 'control_period': {'linspace': [0.1, 0.3, 3]}},
        'random': {'initial_angular_momentum': {'uniform': [[0.9, 0.0, 0.0],
                                                            [1.0, 0.2, 0.2]]},
                   'inertia_2': {'normal': {'mean': 5.0, 'std': 0.1}, 'seed': 5}}}


def test_rows_are_grid_times_samples_times_repeats_last_fastest():
    cases = expand(GRID).cases
    assert len(cases) == 2 * 3 * 3 * 2
    assert [c.gain for c in cases[:18]] == [0.1] * 18 and cases[18].gain == 0.2
    assert [c.control_period for c in cases[:18:6]] == pytest.approx([0.1, 0.2, 0.3])
    # repeats share everything but the seed; samples differ in the drawn values
    assert cases[0].initial_angular_momentum == cases[1].initial_angular_momentum
    assert cases[0].seed != cases[1].seed
    assert cases[0].initial_angular_momentum != cases[2].initial_angular_momentum
    # samples are the same bodies at every grid point (common random numbers)
    assert [c.inertia for c in cases[:6]] == [c.inertia for c in cases[18:24]]
    assert all(c.duration == 50.0 and c.inertia[0] == 10.0 and c.inertia[2] == 1.0
               for c in cases)


def test_same_spec_same_cases_and_new_seed_other_draws():
    assert expand(GRID).cases == expand(GRID).cases
    other = expand({**GRID, 'seed': 12}).cases
    assert [c.initial_angular_momentum for c in other] != \
        [c.initial_angular_momentum for c in expand(GRID).cases]
    # inertia_2 has a seed of its own: the SPEC seed does not move it
    assert [c.inertia for c in other] == [c.inertia for c in expand(GRID).cases]


def test_row_seeds_spawn_from_spec_seed_and_row_index():
    cases = expand(GRID).cases
    for row in (0, 7, len(cases) - 1):
        state = np.random.SeedSequence(11, spawn_key=(0, row)).generate_state(1)
        assert cases[row].seed == int(state[0])
    assert len({c.seed for c in cases}) == len(cases)


def test_distributions_draw_with_their_stated_parameters():
    spec = {'seed': 3, 'samples': 400, 'random': {
        'gain': {'lognormal': [np.log(0.1), 0.2]},
        'gyro_noise_std': {'uniform': {'low': 1e-4, 'high': 2e-4}},
        'mounting_error': {'normal': [0.0, [0.01, 0.0, 0.02]]}}}
    cases = expand(spec).cases
    gains = np.array([c.gain for c in cases])
    expected = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(1, 0))).lognormal(
        np.log(0.1), 0.2, 400)
    assert gains.tolist() == expected.tolist()
    noise = np.array([c.gyro_noise_std for c in cases])
    assert noise.min() >= 1e-4 and noise.max() <= 2e-4
    mounting = np.array([c.mounting_error for c in cases])
    assert np.all(mounting[:, 1] == 0.0) and 0.015 < mounting[:, 2].std() < 0.025


def test_logspace_is_geometric_and_vectors_vary_whole():
    campaign = expand({'grid': {'gyro_noise_std': {'logspace': [1e-4, 1e-2, 3]},
                                'initial_angular_momentum': [[1, 0.1, 0.1], [0.1, 1, 0.1]],
                                'actuation': ['wrench', 'magnetorquer']}})
    assert campaign.axes['gyro_noise_std'] == pytest.approx([1e-4, 1e-3, 1e-2])
    assert len(campaign.cases) == 12
    assert campaign.cases[0].initial_angular_momentum == (1.0, 0.1, 0.1)
    assert {c.actuation for c in campaign.cases} == {'wrench', 'magnetorquer'}


def test_model_inertia_per_component_starts_from_true_inertia():
    cases = expand({'base': {'inertia': [12.0, 6.0, 2.0]},
                    'grid': {'model_inertia_1': [11.0, 13.0]}}).cases
    assert [c.model_inertia for c in cases] == [(11.0, 6.0, 2.0), (13.0, 6.0, 2.0)]
    assert all(c.inertia == (12.0, 6.0, 2.0) for c in cases)
    # a drawn true inertia: the model takes the drawn components it does not set itself
    cases = expand({'samples': 3, 'grid': {'model_inertia_1': [11.0]},
                    'random': {'inertia_2': {'uniform': [4.0, 6.0]}}}).cases
    assert [c.model_inertia for c in cases] == [(11.0, c.inertia[1], 1.0) for c in cases]
    assert len({c.inertia[1] for c in cases}) == 3


def test_a_spec_without_axes_is_one_case_of_the_base():
    (case,) = expand({'base': {'gain': -0.1}}).cases
    assert case.gain == -0.1 and case.duration == Case().duration


def test_load_spec_reads_dotless_floats_digest_ignores_layout(tmp_path):
    path = tmp_path / 'spec.yaml'
    path.write_text('# a comment\ngrid:\n  gyro_noise_std: [0, 1e-3]\nseed: 1\n')
    campaign = load_spec(path)
    assert campaign.axes['gyro_noise_std'] == [0.0, 1e-3]
    other = tmp_path / 'other.yaml'
    other.write_text('seed: 1\ngrid: {gyro_noise_std: [0, 0.001]}\n')
    assert load_spec(other).digest == campaign.digest == spec_digest(
        {'seed': 1, 'grid': {'gyro_noise_std': [0, 0.001]}})
    assert spec_digest({'seed': 2, 'grid': {'gyro_noise_std': [0, 0.001]}}) != campaign.digest


@pytest.mark.parametrize(('spec', 'message'), [
    ({'gird': {'gain': [1]}}, "SPEC: unknown key 'gird'; did you mean 'grid'?"),
    ({'grid': {'gian': [0.1]}}, "grid: unknown key 'gian'; did you mean 'gain'?"),
    ({'base': {'inertia_4': 1.0}}, "base: unknown key 'inertia_4'; did you mean 'inertia_3'?"),
    ({'random': {'gain': {'unifrom': [0, 1]}}},
     "random.gain: unknown key 'unifrom'; did you mean 'uniform'?"),
    ({'grid': {'gain': []}}, 'grid.gain: an empty list of values'),
    ({'grid': {'gain': {'linspace': [0.1, 1.0, 0]}}}, 'grid.gain.linspace: an empty range'),
    ({'random': {'gain': {'uniform': [1.0, 0.5]}}}, 'random.gain.uniform: an empty range'),
    ({'grid': {'control_period': [0.1, -0.1]}},
     'grid.control_period (row 1): control_period = -0.1: must be in [1e-06, 10.0]'),
    ({'base': {'dt': 0.0}}, 'base.dt (row 0): dt = 0.0: must be in [1e-06, 10.0], got 0.0'),
    ({'base': {'duration': 0.0}}, 'base.duration (row 0): duration = 0.0: must be > 0 s'),
    ({'base': {'gain': 'high'}}, "base.gain: must be a number, got 'high' (str)"),
    ({'grid': {'gain': [0.1, True]}}, 'grid.gain[1]: must be a number, got True (bool)'),
    ({'base': {'inertia': [10, 5]}}, 'base.inertia: must be a list of 3 numbers'),
    ({'base': {'energy_conserving_hold': 'yes'}},
     "base.energy_conserving_hold: must be true or false, got 'yes'"),
    ({'base': {'actuation': 'motors'}},
     "base.actuation: must be one of wrench, magnetorquer, got 'motors'"),
    ({'base': {'torque_limit': -1.0}}, ('base.torque_limit (row 0): torque_limit = -1.0: must '
     'be >= 0.0, got -1.0 (controller parameter torque_limit)')),
    ({'grid': {'inertia_3': [1.0, -1.0]}}, ('grid.inertia_3 (row 1): inertia = (10.0, 5.0, '
     '-1.0): inertia tensor must be positive definite')),
    ({'base': {'gyro_noise_std': -1e-3}}, ('base.gyro_noise_std (row 0): gyro_noise_std = '
     '-0.001: must be >= 0')),
    ({'random': {'gyro_noise_std': {'normal': [0.0, -1.0]}}},
     'random.gyro_noise_std.normal.std: must be >= 0'),
    ({'random': {'actuation': {'uniform': [0, 1]}}},
     'random.actuation: actuation is not numeric; list its values in grid'),
    ({'samples': 0}, 'samples: must be >= 1, got 0'),
    ({'repeats': 1.5}, 'repeats: must be an integer, got 1.5'),
    ({'seed': -1}, 'seed: must be >= 0, got -1'),
    ({'base': {'seed': 4}, 'repeats': 2}, 'repeats: 2 repeats need their own seeds'),
    ({'base': {'gain': 0.1}, 'grid': {'gain': [0.2]}},
     'grid.gain: also set in base.gain; set it in one place'),
    ({'grid': {'inertia': [[10, 5, 1]], 'inertia_2': [4.0]}},
     'grid.inertia_2: inertia is varied whole in grid.inertia'),
    ({'grid': {'gain': {'logspace': [0.0, 1.0, 3]}}},
     'grid.gain.logspace: logspace needs endpoints > 0'),
    (['gain'], 'SPEC: must be a mapping'),
])
def test_a_bad_spec_gets_one_error_naming_the_key(spec, message):
    with pytest.raises(ConfigError) as error:
        expand(spec)
    assert message in str(error.value)


def test_an_unreadable_spec_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match='cannot read it'):
        load_spec(tmp_path / 'missing.yaml')


def test_a_spec_file_of_invalid_yaml_is_a_config_error(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('grid: [unclosed\n')
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_spec(bad)
