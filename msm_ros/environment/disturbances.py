# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Environmental disturbance torques on the simulated body, body frame, N·m.

They are the plant's: the controller's law does not know them.

Gravity gradient τ_gg = 3μ/|r|³ r̂ × σ r̂ (r̂ the body-frame unit vector to the body from the
Earth's centre), a residual magnetic dipole τ = m_res × B (A·m², T), a constant torque and a
white random torque (N(0, std²) per axis, drawn once per sample period and held). Each is off
by default. Their effect on the aligned spin: docs/physics.md §10.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from msm_ros.environment.geomagnetic import EARTH_MU
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array, Vector3

__all__ = ['gravity_gradient_torque', 'Disturbances']


def gravity_gradient_torque(inertia: InertiaTensor, position: Array, mu: float = EARTH_MU
                            ) -> Array:
    """3μ/|r|³ r̂ × σ r̂ (N·m) for the body-frame position r (m) of the body from the Earth."""
    r = np.asarray(position, dtype=float)
    distance = float(np.linalg.norm(r))
    unit = r / distance
    torque: Array = 3.0 * mu / distance ** 3 * np.cross(unit, inertia.matrix @ unit)
    return torque


@dataclass(frozen=True)
class Disturbances:
    """The disturbance torques that are on (the defaults: none).

    Attributes:
        gravity_gradient: add τ_gg (needs the orbit position).
        residual_dipole: m_res, A·m², body frame (needs the field).
        constant_torque: N·m, body frame.
        random_torque_std: N·m per axis, white, held over each sample period.
    """

    gravity_gradient: bool = False
    residual_dipole: Vector3 = (0.0, 0.0, 0.0)
    constant_torque: Vector3 = (0.0, 0.0, 0.0)
    random_torque_std: float = 0.0

    @property
    def active(self) -> bool:
        """Any disturbance on."""
        return bool(self.gravity_gradient or any(self.residual_dipole)
                    or any(self.constant_torque) or self.random_torque_std)

    def torque(self, inertia: InertiaTensor, position: Sequence[float], field: Sequence[float],
               rng: np.random.Generator) -> Array:
        """The summed disturbance torque, N·m, for the body-frame position (m) and field (T)."""
        total = np.array(self.constant_torque, dtype=float)
        if self.gravity_gradient and any(position):  # zero position: the orbit has stopped
            total += gravity_gradient_torque(inertia, np.asarray(position, dtype=float))
        if any(self.residual_dipole):
            total += np.cross(self.residual_dipole, field)
        if self.random_torque_std:
            total += rng.normal(0.0, self.random_torque_std, 3)
        return total
