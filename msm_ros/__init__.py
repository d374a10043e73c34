# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_ros: the metriplectic servo-motor (Materassi & Morrison) on a ROS 2 graph.

Layers, each importing only those before it (test/repo/test_layers.py): the foundations (errors,
units, config, compat, typing); :mod:`msm_ros.physics`; :mod:`msm_ros.law` (the MSM torque, eq.
tau.servo.L, and its Casimirs); :mod:`msm_ros.servo` (the laws the nodes share, the NodeCore
contract); the node cores :mod:`msm_ros.controller`, :mod:`msm_ros.simulator`,
:mod:`msm_ros.allocator` beside :mod:`msm_ros.bag`; :mod:`msm_ros.analysis` and
:mod:`msm_ros.campaign`; :mod:`msm_ros.nodes` (the rclpy shells, the only layer that imports
rclpy); :mod:`msm_ros.apps`.
"""

__all__ = ['__version__']

__version__ = '0.1.0'
