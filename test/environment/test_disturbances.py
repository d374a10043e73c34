# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Disturbance torques on the simulated body: the gravity-gradient formula, the residual
dipole and constant torques as the plant applies them, the seeded random torque, and the
campaign fields that sweep them and the space environment (scalar engine; the batch engine
refuses them)."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
import yaml

from msm_ros.campaign.batch import check_case
from msm_ros.campaign.outputs import csv_text
from msm_ros.campaign.scalar import run_case
from msm_ros.campaign.schema import RESULT_FIELDS, Case
from msm_ros.campaign.spec import expand
from msm_ros.environment.disturbances import gravity_gradient_torque
from msm_ros.environment.geomagnetic import EARTH_MU, DipoleOrbitField, rotate_inverse
from msm_ros.environment.orbit import ISS_LIKE_TLE
from msm_ros.errors import ConfigError
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from support.paths import REPO

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])
CONFIG = REPO / 'config'


def _core(**overrides) -> SimulatorCore:
    return SimulatorCore(parse_parameters(simulator_specs(), overrides), lockstep=True)


def test_gravity_gradient_vanishes_along_a_principal_axis():
    for axis in np.eye(3):
        assert not np.any(gravity_gradient_torque(PAPER, 6.9e6 * axis))


def test_gravity_gradient_at_45_degrees_is_1_5_n2_delta_i():
    radius = 6.9e6
    position = radius * np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    torque = gravity_gradient_torque(PAPER, position)
    # r̂ = (1, 1, 0)/√2: r̂ × σr̂ = (I₂ − I₁)/2 ẑ
    np.testing.assert_allclose(torque, [0.0, 0.0, 1.5 * EARTH_MU / radius ** 3 * (5.0 - 10.0)],
                               rtol=1e-12)


def test_plant_gets_command_plus_constant_and_dipole_torques():
    dipole, constant = (0.5, -0.2, 0.1), (1e-5, 0.0, -2e-5)
    core = _core(residual_dipole=list(dipole), disturbance_torque=list(constant))
    reference = _core().plant
    orbit = DipoleOrbitField()
    for k in range(5):
        field = rotate_inverse(reference.quaternion, orbit.inertial(k * 0.1).tolist())
        command = (1e-4, 0.0, 0.0)
        core.step(command)
        reference.advance(np.array(command) + constant + np.cross(dipole, field), 0.1)
    np.testing.assert_allclose(core.plant.momentum, reference.momentum, rtol=0, atol=1e-15)


def test_random_torque_is_seeded_and_of_its_std():
    runs = [_core(disturbance_torque_std=1e-3, seed=seed) for seed in (3, 3, 4)]
    quiet = _core()
    for core in (*runs, quiet):
        for _ in range(200):
            core.step((0.0, 0.0, 0.0))
    assert runs[0].plant.momentum.tolist() == runs[1].plant.momentum.tolist()
    assert runs[0].plant.momentum.tolist() != runs[2].plant.momentum.tolist()
    # 200 kicks of τh (σ = 1e-3 N·m, h = 0.1 s) per axis: |ΔL| ≈ σh√(3·200) = 2.4e-3 N·m·s,
    # which the free motion stretches or shrinks by a few
    for core in runs:
        offset = np.linalg.norm(core.plant.momentum - quiet.plant.momentum)
        assert 0.3 * 2.4e-3 < offset < 4 * 2.4e-3


def test_campaign_sweeps_a_disturbance_on_the_scalar_engine():
    quiet, pushed = (run_case(Case(duration=200.0, disturbance_torque=torque))
                     for torque in ((0.0, 0.0, 0.0), (1e-3, 0.0, 0.0)))
    # along the axis the body spins about at first (ω₁ ≈ 0.1 rad/s): 1e-3 N·m does ~20 mJ of
    # work in 200 s on H₀ = 56 mJ, which the workless law cannot take out
    assert pushed['relative_energy_drift'] > quiet['relative_energy_drift'] + 0.2


def test_batch_engine_refuses_a_space_field_naming_it():
    with pytest.raises(ConfigError, match=r'gravity_gradient.*--engine scalar'):
        check_case(Case(gravity_gradient=True))


@pytest.mark.parametrize('name, count', [('sweep_disturbances', 27),
                                         ('sweep_disturbances_random', 36),
                                         ('sweep_disturbances_orbit', 36)])
def test_disturbance_specs_expand_through_the_node_validators(name, count):
    spec = yaml.safe_load((CONFIG / f'{name}.yaml').read_text())
    assert len(expand(spec).cases) == count


def test_a_bad_space_field_in_a_spec_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match=r'grid\.orbit.*circular, tle'):
        expand({'grid': {'orbit': ['circular', 'kepler']}})


def test_runs_csv_holds_the_tle_lines_in_one_cell():
    text = csv_text([Case(orbit='tle', tle=ISS_LIKE_TLE)], [dict.fromkeys(RESULT_FIELDS, 0.0)])
    row = next(csv.DictReader(io.StringIO(text)))
    assert row['tle'].splitlines() == list(ISS_LIKE_TLE) and row['orbit'] == 'tle'
