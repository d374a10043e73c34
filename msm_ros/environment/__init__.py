# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The space environment (pure): orbits (circular, SGP4), the geomagnetic field, disturbances.

SI units; frames named in each module. Validation and derivations: docs/physics.md §9–10.
"""
