# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The colcon path: `colcon build` gives the layout `ros2 run msm_ros <exe>` uses."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from support.paths import BIN, REPO

EXECUTABLES = ('msm_simulator', 'msm_controller', 'msm_graph', 'msm_allocator')


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory) -> Path:
    workspace = tmp_path_factory.mktemp('ws')
    source = workspace / 'src' / 'msm_ros'
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', '*.egg-info', '__pycache__', 'output',
        '.pytest_cache', '.hypothesis', '.mypy_cache', '.ruff_cache'))
    env = {**os.environ, 'PATH': f'{BIN}{os.pathsep}{os.environ["PATH"]}'}
    result = subprocess.run([str(BIN / 'colcon'), 'build', '--base-paths', 'src'],
                            cwd=workspace, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return workspace / 'install'


def _ros_env(install: Path) -> dict[str, str]:
    """What sourcing install/setup.bash sets for this package."""
    prefix = install / 'msm_ros'
    site = next((prefix / 'lib').glob('python3*/site-packages'))
    return {**os.environ, 'AMENT_PREFIX_PATH': str(prefix),
            'PYTHONPATH': os.pathsep.join([str(site), *sys.path[1:]])}


def test_colcon_installs_executables_where_ros2_run_looks(colcon_install):
    prefix = colcon_install / 'msm_ros'
    for name in EXECUTABLES:
        assert os.access(prefix / 'lib' / 'msm_ros' / name, os.X_OK), name
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'msm_ros').exists()
    assert (prefix / 'share' / 'msm_ros' / 'package.xml').exists()
    assert (prefix / 'share' / 'msm_ros' / 'config' / 'msm.yaml').exists()


def test_colcon_build_compiles_the_kernels_ahead_of_time_into_the_install(colcon_install):
    code = ('import msm_ros.jit as jit; '
            "print(jit.ahead_of_time().__file__, jit.__file__)")
    result = subprocess.run([sys.executable, '-c', code], env=_ros_env(colcon_install),
                            capture_output=True, text=True, cwd=colcon_install, check=True)
    module, source = (Path(name) for name in result.stdout.split())
    assert module.parent == source.parent and colcon_install in source.parents


@pytest.mark.dds
def test_ros2_run_resolution_starts_the_installed_graph(colcon_install, tmp_path):
    env = _ros_env(colcon_install)
    # `ros2 run msm_ros msm_graph` = <ament prefix of msm_ros>/lib/msm_ros/msm_graph
    find = ('from ament_index_python.packages import get_package_prefix; '
            "print(get_package_prefix('msm_ros'))")
    prefix = subprocess.run([sys.executable, '-c', find], env=env, capture_output=True,
                            text=True, check=True).stdout.strip()
    exe = Path(prefix) / 'lib' / 'msm_ros' / 'msm_graph'
    result = subprocess.run([sys.executable, str(exe), '--ros-args', '-p',
                             'simulator:duration:=5.0'], env=env, capture_output=True,
                            text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    # it found its params file through the ament index, not the source tree
    assert f'params {colcon_install}' in result.stdout
    assert '50 steps, 0 missed replies' in result.stdout
