# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""benchmarks/peers.py on tiny runs: msm_ros's engines against the DOP853 reference, a peer
that is not installed reported absent, and each installed peer's loop."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from support.paths import REPO

sys.path.insert(0, str(REPO / 'benchmarks'))
import peers

PERIODS = 30  # 3 s of the loop


def test_msm_ros_engines_follow_the_reference_and_keep_free_h():
    figures = peers.run_engines(PERIODS, bodies=3, repeats=1, keys=('scalar', 'batch'))
    for result in figures.values():
        assert result['L_error'] < 1e-8 and result['H_error'] < 1e-8
        assert result['free_H_drift'] < 1e-13
        assert result['body_steps_per_s'] > 0.0
    assert figures['scalar']['L_error'] == figures['batch']['L_error']


def test_the_held_torque_moves_the_reference_momentum():
    free, driven = peers.reference(0.0, PERIODS), peers.reference(peers.GAIN, PERIODS)
    assert abs(np.linalg.norm(free) - np.linalg.norm(peers.L0)) < 1e-12
    assert abs(np.linalg.norm(driven) - np.linalg.norm(peers.L0)) > 1e-4


def test_a_peer_not_installed_is_reported_absent(monkeypatch):
    monkeypatch.setitem(sys.modules, 'mujoco', None)
    for name in ('Basilisk', 'Basilisk.architecture', 'Basilisk.simulation',
                 'Basilisk.utilities'):  # None: the import fails, even once imported
        monkeypatch.setitem(sys.modules, name, None)
    figures = peers.run_engines(PERIODS, bodies=1, repeats=1,
                                keys=('scalar', 'mujoco_0.1', 'basilisk'))
    assert 'pip install mujoco' in figures['mujoco_0.1']['absent']
    assert 'pip install bsk' in figures['basilisk']['absent']
    assert 'absent: bsk is not installed' in peers.markdown(figures)
    assert 'L_error' in figures['scalar']


def test_mujoco_loop_rotated_each_step_beats_the_world_held_torque():
    pytest.importorskip('mujoco', reason='mujoco (the extra "peers") is not installed here')
    figures = peers.run_engines(PERIODS, bodies=1, repeats=1,
                                keys=('mujoco_0.01', 'mujoco_0.01_world'))
    every, once = figures['mujoco_0.01'], figures['mujoco_0.01_world']
    assert every['L_error'] < once['L_error'] < 1e-3
    assert every['free_H_drift'] < 1e-12


def test_basilisk_loop_applies_each_torque_in_its_own_period():
    pytest.importorskip('Basilisk', reason='bsk (the extra "peers") is not installed here')
    # a torque a period late (ExtForceTorque reading before the module) leaves ‖L‖ 1.4e-5 off
    assert peers.run_engines(PERIODS, bodies=1, repeats=1,
                             keys=('basilisk',))['basilisk']['L_error'] < 1e-7
