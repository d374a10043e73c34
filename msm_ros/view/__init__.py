# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The 3-D view of the body (pure, no rclpy): scene geometry and the /tf of a recording."""
