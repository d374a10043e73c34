# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 shells over the pure core: they convert messages, call the core and publish."""
