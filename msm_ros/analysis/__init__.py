# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""What a recording says (pure): invariants and alignment, replay, and the paper's plots."""
