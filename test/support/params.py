# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Params files for the graph tests: the paper's body in lockstep, as msm_graph runs it."""

from __future__ import annotations


def write_params(path, gain, momentum, duration):
    """Write ``path``: the paper's body in lockstep for ``duration`` s at ``gain`` from L(0)."""
    path.write_text(f"""/**:
  ros__parameters:
    inertia: [10.0, 5.0, 1.0]
/simulator:
  ros__parameters:
    initial_angular_momentum: {list(map(float, momentum))}
    mode: lockstep
    dt: 0.1
    control_period: 0.1
    duration: {duration}
    lockstep_timeout: 30.0
/msm_controller:
  ros__parameters:
    gain: {gain}
""")
    return path
