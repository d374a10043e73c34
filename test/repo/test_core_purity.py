# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The functional core imports no rclpy: it is usable (and tested) without ROS."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import msm_ros


def test_core_modules_import_without_rclpy():
    core = [m.name for m in pkgutil.walk_packages(msm_ros.__path__, 'msm_ros.')
            if not m.name.startswith('msm_ros.nodes')]
    assert 'msm_ros.law.metriplectic' in core
    code = ('import importlib, sys\n'
            f'for name in {core!r}: importlib.import_module(name)\n'
            "leaked = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('rclpy', 'rosidl_runtime_py', 'sensor_msgs', 'geometry_msgs'))\n"
            'assert not leaked, leaked\n')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
