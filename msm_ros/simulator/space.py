# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's space environment from its parameters (pure): orbit, field, disturbances.

``orbit: circular`` with ``field_model: dipole`` (the defaults) is the tilted dipole along the
circular orbit, evaluated directly (:class:`~msm_ros.environment.geomagnetic.DipoleOrbitField`);
``orbit: tle`` or ``field_model: igrf`` tabulate the orbit and its field
(:class:`~msm_ros.environment.orbit_table.OrbitTable`). The disturbance torques act on the plant
only (:class:`~msm_ros.environment.disturbances.Disturbances`).
docs/physics.md#9-the-space-environment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from msm_ros.environment.disturbances import Disturbances
from msm_ros.environment.geomagnetic import DipoleOrbitField, rotate_inverse
from msm_ros.environment.orbit import TleOrbit, parse_epoch
from msm_ros.environment.orbit_table import OrbitTable
from msm_ros.physics.attitude import Quaternion
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

__all__ = ['Environment', 'environment_from_parameters', 'disturbances_from_parameters',
           'DEFAULT_EPOCH', 'body_disturbance']

#: Sim time 0 of a circular orbit in the IGRF (no TLE epoch to take), UTC.
DEFAULT_EPOCH = '2025-01-01T00:00:00Z'

Environment = DipoleOrbitField | OrbitTable


def environment_from_parameters(values: Mapping[str, Any]) -> Environment:
    """The orbit and field of parsed simulator parameters.

    Raises:
        ConfigError: a bad TLE, epoch or date (the line and the reason).
    """
    dipole = DipoleOrbitField(altitude=values['orbit_altitude'],
                              inclination=math.radians(values['orbit_inclination']),
                              field_strength=values['field_strength'],
                              dipole_tilt=math.radians(values['dipole_tilt']))
    if values['orbit'] == 'circular' and values['field_model'] == 'dipole':
        return dipole
    epoch = parse_epoch(values['epoch']) if values['epoch'] else None
    orbit: DipoleOrbitField | TleOrbit = dipole
    if values['orbit'] == 'tle':
        orbit = TleOrbit(tuple(values['tle']), epoch)  # the length is TleOrbit's check
        epoch = orbit.start
    start = epoch if epoch is not None else parse_epoch(DEFAULT_EPOCH)
    return OrbitTable(orbit, values['field_model'], dipole, start)


def disturbances_from_parameters(values: Mapping[str, Any]) -> Disturbances:
    """The disturbance torques of parsed simulator parameters (all off by default)."""
    x, y, z = values['residual_dipole']
    a, b, c = values['disturbance_torque']
    return Disturbances(gravity_gradient=values['gravity_gradient'],
                        residual_dipole=(x, y, z), constant_torque=(a, b, c),
                        random_torque_std=values['disturbance_torque_std'])


def body_disturbance(disturbances: Disturbances, environment: Environment,
                     inertia: InertiaTensor, time: float, quaternion: Quaternion,
                     rng: np.random.Generator) -> Array:
    """The disturbance torque (N·m, body frame) at sim time t (s).

    ``quaternion``: the body → inertial attitude (unit quaternion x, y, z, w).
    """
    position = rotate_inverse(quaternion, environment.position(time).tolist())
    field = rotate_inverse(quaternion, environment.inertial(time).tolist())
    return disturbances.torque(inertia, position, field, rng)
