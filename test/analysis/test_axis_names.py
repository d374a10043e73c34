# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""What users read names the principal axes as the paper does, never by a 0-based index.

L(1) is the major axis, L(2) the intermediate, L(3) the minor one, each with its moment:
in msm_analyze's report and summary.json, msm_graph's summary, msm_paper's table and the
controller's /diagnostics keys.
"""

from __future__ import annotations

import json
import re

import numpy as np

from msm_ros.apps import paper
from msm_ros.apps.analyze import main as analyze_main
from msm_ros.controller.diagnostics import ControllerState, InputWindow, assess
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.core import WatchdogState
from msm_ros.simulator.summary import summarize
from support.bags import MOMENTS, trajectory, write_recording

#: "axis 2", "axis0", "angle_axis1", "axes 0": an axis named by its index.
INDEXED_AXIS = re.compile(r'ax[ie]s[\s_]*\d')
#: The body x axis carries the largest moment: the recordings here align with it.
MAJOR_X = InertiaTensor.from_values(MOMENTS)


def _indexed_axes(document, path: str = '') -> list[str]:
    """Places in a JSON document where an axis is an index: in a key, a value or a string."""
    found = []
    if isinstance(document, dict):
        for key, value in document.items():
            if INDEXED_AXIS.search(key):
                found.append(f'{path}/{key}')
            if 'axis' in key and isinstance(value, int) and not isinstance(value, bool):
                found.append(f'{path}/{key} = {value}')
            found += _indexed_axes(value, f'{path}/{key}')
    elif isinstance(document, list):
        for k, value in enumerate(document):
            found += _indexed_axes(value, f'{path}[{k}]')
    elif isinstance(document, str) and INDEXED_AXIS.search(document):
        found.append(f'{path}: {document!r}')
    return found


def test_msm_analyze_outputs_name_axes_as_the_paper(tmp_path, capsys):
    t, momentum = trajectory([1.0, 0.05, 0.05], 0.1, 150.0)
    bag = write_recording(tmp_path / 'run.mcap', t, momentum, 0.1)
    out = tmp_path / 'out'
    assert analyze_main([str(bag), '--output', str(out), '--inertia', *map(str, MOMENTS),
                         '--gain', '0.1', '--no-plots']) == 0
    report = capsys.readouterr().out
    summary = json.loads((out / 'summary.json').read_text())
    assert 'target L(1) (major, I = 10 kg·m²): alignment' in report
    assert summary['target_axis'] == 'L(1)' and summary['target_role'] == 'major'
    assert list(summary['principal_moments'].items()) == [('L(1)', 10.0), ('L(2)', 5.0),
                                                          ('L(3)', 1.0)]
    assert list(summary['final_axis_angles_deg']) == ['L(1)', 'L(2)', 'L(3)']
    assert summary['final_axis_angles_deg']['L(1)'] == summary['alignment_deg']
    header = (out / 'timeseries.csv').read_text().split('\n', 1)[0].split(',')
    assert [name for name in header if name.startswith('angle')] == [
        'angle_L1_deg', 'angle_L2_deg', 'angle_L3_deg']
    assert not INDEXED_AXIS.search(report)
    assert _indexed_axes(summary) == []


def test_graph_summary_lines_and_json_name_axes_major_first():
    plant = RigidBodyPlant(InertiaTensor.from_values([1.0, 5.0, 10.0]), np.array([0.1, 0.1, 1.0]),
                           max_step=0.1)
    for gain, target in ((0.1, 'L(1) (major, I = 10 kg·m²)'),
                         (-0.1, 'L(3) (minor, I = 1 kg·m²)')):
        summary = summarize(plant, gain)
        text = summary.format()
        assert f'target {target}, body direction' in text
        assert 'L(1) (I = 10 kg·m²)' in text and 'L(3) (I = 1 kg·m²)' in text
        assert list(summary.as_dict()['axis_angles_deg']) == ['L(1)', 'L(2)', 'L(3)']
        assert not INDEXED_AXIS.search(text)
        assert _indexed_axes(summary.as_dict()) == []
    assert summarize(plant).as_dict()['target_axis'] is None


def test_msm_paper_table_names_the_target_axis_with_its_moment(tmp_path, monkeypatch):
    monkeypatch.setattr(paper, 'CASES', paper.CASES[::3])  # one positive, one negative gain
    assert paper.main(['--output-dir', str(tmp_path), '--duration', '5', '--graph',
                       'none']) == 0
    table = (tmp_path / 'table.md').read_text()
    assert '| L(1) (major, I = 10 kg·m²) |' in table
    assert '| L(3) (minor, I = 1 kg·m²) |' in table
    assert not INDEXED_AXIS.search(table)
    rows = json.loads((tmp_path / 'table.json').read_text())
    assert [row['continuous']['target_axis'] for row in rows] == ['L(1)', 'L(3)']
    assert _indexed_axes(rows) == []


def test_diagnostics_keys_name_the_target_axis():
    window = InputWindow()
    window.add(0.001, False)
    names = {}
    for gain in (0.2, -0.2):
        state = ControllerState(window=window, window_seconds=1.0,
                                watchdog=WatchdogState.ACTIVE, silence=0.0, imu_timeout=0.5,
                                rejected={}, rejected_in_window=0, qos_incompatible=0,
                                inertia=InertiaTensor.from_values([1.0, 5.0, 10.0]),
                                gain=gain, omega=np.array([0.1, 0.2, 0.3]),
                                torque=np.zeros(3))
        _, _, values = assess(state)
        keys = [key for key, _ in values]
        names[gain] = [key for key in keys if key.startswith('alignment')]
        assert not any(INDEXED_AXIS.search(key) for key in keys)
    assert names == {0.2: ['alignment to L(1) [deg]'], -0.2: ['alignment to L(3) [deg]']}
