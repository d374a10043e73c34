# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Where the installed ``config/msm.yaml`` (the paper's scenario) lives."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

__all__ = ['default_params_file']

_NAME = 'msm.yaml'


def default_params_file() -> Path:
    """The package's ``share/msm_ros/config/msm.yaml``.

    Looked up in the ament index (colcon install), then under the running interpreter's
    prefix (pip install into a virtual environment), then in the source tree (editable).
    """
    candidates = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        with contextlib.suppress(PackageNotFoundError, LookupError, OSError,
                                 ValueError):  # no ament index
            candidates.append(Path(get_package_share_directory('msm_ros')) / 'config')
    except ImportError:
        pass
    candidates += [Path(sys.prefix) / 'share' / 'msm_ros' / 'config',
                   Path(__file__).resolve().parent.parent / 'config']
    for folder in candidates:
        if (folder / _NAME).is_file():
            return folder / _NAME
    raise FileNotFoundError(f'{_NAME} not found in ' + ', '.join(map(str, candidates)))
