# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""One campaign run: what it takes (:class:`Case`) and what it reports (:data:`RESULT_FIELDS`).

A case is the sampled closed loop of the nodes (simulator body + controller pipeline) reduced
to the quantities a design study varies. Names follow the node parameters
(docs/parameters.md) where one exists; SI units. Every runner (the scalar reference path and
the vectorized batch path) takes the same cases and returns the same fields, so that their
rows can be compared one for one.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Literal

from msm_ros.typing import Vector3

__all__ = ['Case', 'CASE_FIELDS', 'RESULT_FIELDS', 'ACTUATIONS', 'ALIGNED_DEG', 'SPACE_FIELDS']

#: Actuation modes a campaign can sweep (the simulator's ``actuation`` values).
ACTUATIONS = ('wrench', 'magnetorquer')
#: The angle (degrees) between L and the target axis at which a run counts as aligned.
ALIGNED_DEG = 1.0


@dataclass(frozen=True)
class Case:
    """One closed-loop run.

    ``inertia`` is the body's true principal moments (kg·m², body frame); ``model_inertia``
    the controller's (its ``inertia`` parameter: uncertainty = the difference), None = exact.
    ``mounting_error`` is the rotation vector (rad) of the gyro's true mounting that the
    controller does not know. ``torque_limit`` (N·m) and ``dipole_limit`` (A·m²): 0 = none.
    ``latency`` is the transport delay (s) from sample to applied torque.
    The space environment (simulator parameters of the same names, docs/physics.md): ``orbit``
    circular | tle with ``tle`` (the two lines) and ``epoch`` (UTC ISO 8601, '' = the TLE's),
    ``field_model`` dipole | igrf, and the disturbances on the body alone:
    ``gravity_gradient``, ``residual_dipole`` (A·m²), ``disturbance_torque`` (N·m, body
    frame) and ``disturbance_torque_std`` (N·m per axis). The batch engine runs the defaults
    only (circular, dipole, none); the scalar engine runs them all.
    """

    gain: float = 0.1                      # 2kC', constant Casimir (eq. tau.servo.L)
    control_period: float = 0.1            # s
    duration: float = 1500.0               # s of sim time
    dt: float = 0.1                        # s, the plant's longest integration step
    inertia: Vector3 = (10.0, 5.0, 1.0)    # kg·m², principal moments I1 ≥ I2 ≥ I3 or any order
    model_inertia: Vector3 | None = None
    initial_angular_momentum: Vector3 = (1.0, 0.1, 0.1)  # N·m·s, body frame
    gyro_noise_std: float = 0.0            # rad/s
    gyro_bias: Vector3 = (0.0, 0.0, 0.0)   # rad/s, sensor frame
    mounting_error: Vector3 = (0.0, 0.0, 0.0)  # rad, rotation vector
    latency: float = 0.0                   # s
    torque_limit: float = 0.0              # N·m, 0 = none
    dipole_limit: float = 0.0              # A·m², 0 = none
    actuation: Literal['wrench', 'magnetorquer'] = 'wrench'
    energy_conserving_hold: bool = False
    seed: int = 0
    orbit: Literal['circular', 'tle'] = 'circular'
    tle: tuple[str, ...] = ()
    epoch: str = ''
    field_model: Literal['dipole', 'igrf'] = 'dipole'
    gravity_gradient: bool = False
    residual_dipole: Vector3 = (0.0, 0.0, 0.0)      # A·m², body frame
    disturbance_torque: Vector3 = (0.0, 0.0, 0.0)   # N·m, body frame
    disturbance_torque_std: float = 0.0              # N·m per axis, white


#: The space-environment fields (simulator parameters of the same names).
SPACE_FIELDS = ('orbit', 'tle', 'epoch', 'field_model', 'gravity_gradient', 'residual_dipole',
                'disturbance_torque', 'disturbance_torque_std')
#: The input columns of a result row, in this order.
CASE_FIELDS = tuple(f.name for f in fields(Case))

#: What every runner returns per case (SI units, angles in degrees; NaN where it does not
#: apply, e.g. ``time_to_aligned`` of a run that never aligns, ``peak_dipole`` of a wrench run).
RESULT_FIELDS = (
    'final_L1', 'final_L2', 'final_L3',  # N·m·s, body frame
    'final_alignment_deg',     # angle between final L and the target axis
    'aligned',                 # final_alignment_deg ≤ ALIGNED_DEG (bool)
    'time_to_aligned',         # s, first time from which L stays within ALIGNED_DEG
    'relative_energy_drift',   # (H_end − H_0)/H_0
    'peak_torque',             # N·m, max |τ| applied
    'peak_dipole',             # A·m², max |m| (magnetorquer)
    'predicted_decay_rate',    # 1/s, the linear rate of the law at the target (law.decay_rate)
    'steps',                   # control periods run
)
