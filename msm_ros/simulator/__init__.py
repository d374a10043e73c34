# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's pure core (``msm_simulator``): command in, body stepped, IMU sample out."""
