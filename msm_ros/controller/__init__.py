# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The controller's pure core (``msm_controller``): IMU sample in, wrench decision out."""
