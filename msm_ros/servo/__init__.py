# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The laws the node cores share (pure, no rclpy): allocation, magnetorquers, limits, authority.

:mod:`.core` holds the contract of a node's pure core; :mod:`.spec` the parameter specs.
"""
