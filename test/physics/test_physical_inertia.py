# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The triangle inequality of principal moments: reported, never refused, unless asked."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from msm_ros.campaign.outputs import summarize_runs
from msm_ros.campaign.scalar import run_scalar
from msm_ros.campaign.spec import expand
from msm_ros.errors import ConfigError
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.simulator.summary import summarize
from support.paths import executable

PAPER = (10.0, 5.0, 1.0)


@pytest.mark.parametrize('moments', [(3.0, 2.0, 1.0), (1.0, 1.0, 1.0), (2.0, 1.0, 1.0)])
def test_moments_within_the_triangle_inequality_are_physical(moments):
    assert InertiaTensor.from_values(moments).physical_problem is None


def test_the_papers_sigma_is_reported_with_the_broken_inequality():
    problem = InertiaTensor.from_values(PAPER).physical_problem
    assert problem is not None
    assert 'I_max ≤ I_mid + I_min (10 > 6)' in problem


def test_a_full_tensor_is_judged_by_its_principal_moments():
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    matrix = rotation @ np.diag(PAPER) @ rotation.T
    assert InertiaTensor.from_values(matrix.ravel()).physical_problem is not None
    physical = rotation @ np.diag((3.0, 2.0, 1.5)) @ rotation.T
    assert InertiaTensor.from_values(physical.ravel()).physical_problem is None


def test_the_run_summary_says_the_body_is_not_physical():
    plant = RigidBodyPlant(InertiaTensor.from_values(PAPER), np.array([1.0, 0.1, 0.1]), 0.1)
    summary = summarize(plant, 0.1)
    assert summary.as_dict()['inertia_problem'] == plant.inertia.physical_problem
    assert 'not a physical body: principal moments (10, 5, 1)' in summary.format()
    body = RigidBodyPlant(InertiaTensor.from_values((3.0, 2.0, 1.5)), np.ones(3), 0.1)
    assert 'not a physical body' not in summarize(body, 0.1).format()


def test_a_sweep_flags_unphysical_rows_and_counts_them():
    campaign = expand({'base': {'duration': 1.0},
                       'grid': {'inertia': [list(PAPER), [3.0, 2.0, 1.5]]}})
    assert campaign.unphysical_rows == (0,)
    summary = summarize_runs(campaign, run_scalar(campaign.cases))
    assert summary['unphysical_inertia_rows'] == 1


def test_a_sweep_refuses_unphysical_model_inertia_naming_row():
    spec = {'unphysical_inertia': 'refuse', 'base': {'duration': 1.0, 'inertia': [3, 2, 1.5]},
            'grid': {'model_inertia': [[3.0, 2.0, 1.5], list(PAPER)]}}
    with pytest.raises(ConfigError, match=r'refuse: row 1: model_inertia .*triangle'):
        expand(spec)


def test_a_sweep_refuses_an_unknown_unphysical_inertia_policy():
    with pytest.raises(ConfigError, match='unphysical_inertia: must be one of flag, refuse'):
        expand({'unphysical_inertia': 'ignore', 'base': {'duration': 1.0}})


@pytest.mark.dds
def test_the_graph_warns_at_start_up_and_in_its_summary(tmp_path):
    params = tmp_path / 'short.yaml'
    params.write_text('simulator:\n  ros__parameters:\n    duration: 1.0\n')
    result = subprocess.run([executable('msm_graph'), '--no-record', '--params-file',
                             str(params)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    output = result.stdout + result.stderr
    assert output.count('inertia: principal moments (10, 5, 1) kg·m² break') == 2  # each node
    assert 'not a physical body: principal moments (10, 5, 1)' in output
