# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Build of the ament_python package msm_ros (colcon, pip); ROS 2 itself is an extra."""

import os
import subprocess
import sys
from glob import glob

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

package_name = 'msm_ros'


class BuildWithKernels(build_py):
    """build_py, then the nodes' kernels compiled ahead of time into the build (msm_ros.jit).

    colcon and pip install what the build holds; an editable install builds them in the
    source tree instead (make kernels). Without numba or a C compiler: a warning, and the
    kernels compile at first use (docs/performance.md, Compiled kernels).
    """

    def run(self):
        """Copy the sources, then build the kernels beside them."""
        super().run()
        if getattr(self, 'editable_mode', False) or os.environ.get('MSM_AOT') == '0':
            return
        done = subprocess.run([sys.executable, '-m', 'msm_ros.jit'], cwd=self.build_lib,
                              env={**os.environ, 'PYTHONPATH': self.build_lib}, check=False)
        if done.returncode:
            self.warn('no ahead-of-time kernels: they compile at first use')

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')
         + glob('config/*.json')),
    ],
    # ROS 2 itself comes from the system (apt/colcon) or from the "ros" extra (PyPI wheels);
    # keeping it out of install_requires lets the same package build under colcon.
    # Upper bounds where msm_ros.compat relies on a library's internals (mcap's private
    # StreamReader._read_record; checked at run time, with a fallback) or on a 0.x API
    # (rosbags' rosbag2.Reader, which reads SQLite3 bags); tested: mcap 1.6, rosbags 0.11.9.
    install_requires=['setuptools', 'numpy', 'scipy', 'mcap>=1.1,<2',
                      'mcap-ros2-support>=0.5,<1', 'rosbags>=0.11,<0.12', 'zstandard', 'lz4',
                      'matplotlib', 'PyYAML',
                      # the space environment (docs/physics.md#9-the-space-environment): Vallado's
                      # SGP4 (TLE orbits) and the IAGA's IGRF (ppigrf ships IGRF-14, needs pandas)
                      'sgp4>=2.20,<3', 'ppigrf>=2.1,<3', 'pandas',
                      # the compiled plant and law kernels (docs/performance.md); 0.68 is the
                      # first with numpy 2.4; MSM_NO_JIT=1 runs the same source as Python
                      'numba>=0.68'],
    extras_require={
        'ros': ['ros-jazzy-rclpy[fastrtps]', 'ros-jazzy-common-interfaces'],
        'paper': ['matplotlib'],
        # msm_sweep on a Dask cluster (--scheduler, --dask-local); the local pool needs none
        'campaign': ['dask[distributed]'],
        # msm_graph --foxglove: the scene live to the Foxglove app (websockets: its test client)
        'foxglove': ['foxglove-sdk>=0.30,<0.31', 'websockets>=12'],
        # the cross-check of the reaction-wheel plant (test/test_basilisk_wheels.py)
        'basilisk': ['bsk'],
        # benchmarks/peers.py: the same closed loop on MuJoCo and Basilisk (make bench)
        'peers': ['mujoco', 'bsk'],
        # ruff and mypy: the static checks of test/test_checks.py (rules in ruff.toml, setup.cfg)
        'test': ['pytest', 'hypothesis', 'colcon-common-extensions', 'colcon-ros',
                 'ruff>=0.17,<0.18', 'mypy>=2.4,<2.5',
                 # WMM2025 (NOAA/BGS), the independent field model the IGRF is checked against
                 'ahrs>=0.4,<0.5'],
    },
    cmdclass={'build_py': BuildWithKernels},
    zip_safe=False,  # the ahead-of-time kernels are an extension module
    maintainer='msm_ros developers',
    maintainer_email='msm_ros@example.org',
    description='Metriplectic servo-motor (Materassi & Morrison) for rigid-body spin control '
                'on ROS 2: simulator, controller, MCAP logging and analysis.',
    license='Apache-2.0',
    python_requires='>=3.10',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'msm_simulator = msm_ros.nodes.simulator:main',
            'msm_controller = msm_ros.nodes.controller:main',
            'msm_graph = msm_ros.nodes.graph:main',
            'msm_paper = msm_ros.apps.paper:main',
            'msm_logger = msm_ros.nodes.logger:main',
            'msm_analyze = msm_ros.apps.analyze:main',
            'msm_allocator = msm_ros.nodes.allocator:main',
            'msm_sweep = msm_ros.apps.sweep:main',
        ],
    },
)
