# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The repository's root and the console scripts installed next to the running interpreter."""

from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent


def executable(name: str) -> str:
    """Path of a console script installed next to the running interpreter."""
    path = BIN / name
    assert path.exists(), f'{name} is not installed in {BIN}; run make venv'
    return str(path)
