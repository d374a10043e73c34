# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The layout shows the architecture: each layer imports only the layers below it.

foundations (errors, units, config, compat, jit, typing) → physics → environment, law → servo
(the shared laws) → the node cores (controller, simulator, allocator), bag and view, side by side
→ analysis, campaign → nodes → apps; only nodes (the ROS shells) import rclpy (test_core_purity.py).
"""

from __future__ import annotations

import ast
from pathlib import Path

from support.paths import REPO

LAYERS = {'errors': 0, 'units': 0, 'config': 0, 'compat': 0, 'jit': 0, 'typing': 0,
          'physics': 1, 'environment': 2, 'law': 2, 'servo': 3, 'controller': 4, 'simulator': 4,
          'allocator': 4, 'bag': 4, 'view': 4, 'analysis': 5, 'campaign': 5, 'nodes': 6, 'apps': 7}


def _layer(module: str) -> int:
    parts = module.split('.')
    if parts[0] != 'msm_ros' or len(parts) == 1:
        raise LookupError(module)
    return LAYERS[parts[1]]


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return {name for name in found if name.startswith('msm_ros.')}


def test_every_module_belongs_to_a_layer():
    package = REPO / 'msm_ros'
    unplaced = [str(p.relative_to(package)) for p in package.rglob('*.py')
                if p.relative_to(package).parts[0].removesuffix('.py') not in LAYERS
                and p.name != '__init__.py']
    assert not unplaced, f'modules outside every layer: {unplaced}'


def test_no_module_imports_a_higher_layer():
    package = REPO / 'msm_ros'
    upward = []
    for path in package.rglob('*.py'):
        relative = path.relative_to(package)
        if len(relative.parts) == 1:
            continue  # msm_ros/__init__.py
        own = LAYERS[relative.parts[0].removesuffix('.py')]
        upward += [f'{relative} ({own}) imports {name} ({_layer(name)})'
                   for name in sorted(_imports(path)) if _layer(name) > own]
    assert not upward, '\n'.join(upward)


def test_the_layer_check_sees_an_upward_import(tmp_path):
    planted = tmp_path / 'planted.py'
    planted.write_text('from msm_ros.nodes.runtime import spin\nimport msm_ros.apps.paper\n')
    assert {_layer(name) for name in _imports(planted)} == {6, 7}
