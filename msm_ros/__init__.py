# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_ros: the metriplectic servo-motor (Materassi & Morrison) on a ROS 2 graph.

Layers, each importing only those before it:

1. :mod:`msm_ros.errors`, :mod:`msm_ros.units`, :mod:`msm_ros.config`: foundations;
2. :mod:`msm_ros.physics`: the rigid body, the law (eq. tau.servo.L), integrators, plant;
3. :mod:`msm_ros.servo`: sensing and actuation, the controller's per-sample pipeline;
4. :mod:`msm_ros.bag`: MCAP writing, reading, decoding and analysis;
5. :mod:`msm_ros.nodes`: the ROS 2 shells (the only layer that imports rclpy);
6. :mod:`msm_ros.apps`: ``msm_paper`` and ``msm_analyze``.
"""

__all__ = ['__version__']

__version__ = '0.1.0'
