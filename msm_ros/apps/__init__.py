# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Applications on the core: ``msm_paper`` (:mod:`.paper`) and ``msm_analyze`` (:mod:`.analyze`)."""
