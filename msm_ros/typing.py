# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The array and vector types of the package, defined once (as rosbags' ``typing``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ['Array', 'Vector3']

#: A float64 array of any shape: one vector (3,), a series (N, 3) or a batch (B, 3).
Array = NDArray[np.float64]
#: One 3-vector on Python floats, the scalar path's form (cheaper than numpy on 3 values).
Vector3 = tuple[float, float, float]
