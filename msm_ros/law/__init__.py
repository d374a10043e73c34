# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The MSM law (pure): the metriplectic torque, its Casimir, and what follows from them.

The torque is :mod:`.metriplectic` (eq. tau.servo.L). Derivations: docs/physics.md.
"""
