# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The number of generated cases each fuzz test ran (printed by conftest at the end)."""

from __future__ import annotations

#: Cases (examples) run per fuzz test in this session, by test id.
FUZZ_CASES: dict[str, int] = {}


def count_case(test: str) -> None:
    """One more case run by the fuzz test ``test`` (called from its body per example)."""
    FUZZ_CASES[test] = FUZZ_CASES.get(test, 0) + 1
