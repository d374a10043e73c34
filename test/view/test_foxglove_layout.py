# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""config/foxglove_layout.json: a 3-D panel on the scene, plots of what its script computes."""

from __future__ import annotations

import json
import re

import yaml

from msm_ros.view.scene import INERTIAL_FRAME
from support.paths import REPO

LAYOUT = json.loads((REPO / 'config' / 'foxglove_layout.json').read_text(encoding='utf-8'))
(SCRIPT,) = (node['sourceCode'] for node in LAYOUT['userNodes'].values())


def _panels(kind: str) -> list[dict]:
    return [config for key, config in LAYOUT['configById'].items() if key.startswith(kind + '!')]


def _placed(tree) -> set[str]:
    if isinstance(tree, str):
        return {tree}
    return _placed(tree['first']) | _placed(tree['second'])


def test_every_panel_is_placed_and_the_3d_panel_follows_world_with_markers():
    assert _placed(LAYOUT['layout']) == set(LAYOUT['configById'])
    (view,) = _panels('3D')
    assert view['followTf'] == INERTIAL_FRAME
    assert view['topics']['/markers']['visible'] is True


def test_plots_read_fields_the_layout_script_outputs_from_imu():
    output = re.search(r'export const output = "([^"]+)"', SCRIPT).group(1)
    assert re.search(r'export const inputs = \["/imu"\]', SCRIPT)
    names = re.search(r'const NAMES = \[([^\]]+)\]', SCRIPT).group(1)
    axes = [name.strip().strip('"') for name in names.split(',')]
    fields = {'momentum_norm', 'energy'} | {f'angle_{name}_deg' for name in axes}
    paths = {path['value'] for plot in _panels('Plot') for path in plot['paths']}
    assert paths == {f'{output}.{field}' for field in fields}


def test_layout_script_inertia_is_that_of_config_msm_yaml():
    inertia = re.search(r'const INERTIA = \[([^\]]+)\]', SCRIPT).group(1)
    config = yaml.safe_load((REPO / 'config' / 'msm.yaml').read_text(encoding='utf-8'))
    assert [float(v) for v in inertia.split(',')] == config['/**']['ros__parameters']['inertia']
