# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Sensing and actuation around the law (pure, no rclpy): what the nodes do, without ROS.

:mod:`.pipeline` (everything the controller does per sample, built from its parameters),
:mod:`.lockstep` (the simulator's lockstep protocol), :mod:`.simulation` (the simulator's
body, gyro and actuator), :mod:`.parameters` (the three nodes' parameter specs and their
parser), and their parts: :mod:`.input_guard` (sample validation, watchdog), :mod:`.sensor`
(mounting, bias, low-pass, the simulator's gyro model), :mod:`.actuator` (torque limits,
the simulator's actuator model) and :mod:`.diagnostics` (the content of ``/diagnostics``).
"""
