# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Two-line element sets the space tests share."""

from __future__ import annotations

from importlib.resources import files

from sgp4 import io as tle_io


def decaying_tle() -> tuple[str, str]:
    """Vallado's 29141 (SGP4-VER.TLE: "last stage of decay - lost in under 420 min")."""
    lines = (files('sgp4') / 'SGP4-VER.TLE').read_text().splitlines()
    return tuple(tle_io.fix_checksum(next(line for line in lines
                                          if line.startswith(f'{n} 29141'))[:68])
                 for n in (1, 2))  # type: ignore[return-value]
