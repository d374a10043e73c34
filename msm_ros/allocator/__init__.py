# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The allocator's pure core (``msm_allocator``): body torque in, actuator commands out."""
