# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The end-of-run summary: final L, |L|, H drift and alignment with the target axis."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.gyrostat import GyrostatPlant
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import axis_label

__all__ = ['RunSummary', 'summarize']


@dataclass(frozen=True)
class RunSummary:
    """What a run ended with (SI units, angles in degrees).

    ``relative_energy_drift`` is (H − H₀)/H₀ as integrated; ``servo_work`` is the work the
    held torque did (equal to H − H₀ up to round-off); ``work_estimate`` is the sampling
    prediction Σ ½h² τ·ω̇ (see :meth:`msm_ros.law.metriplectic.HeldTorqueField.work_estimate`).
    ``target_momentum_norm`` is √(2H·I_target), the |L| of the aligned state at this H.
    Axes carry the paper's names (:meth:`msm_ros.physics.rigid_body.InertiaTensor.principal_axis`):
    ``principal_moments`` and ``axis_angles_deg`` map L(1) (major), L(2), L(3) (minor), in
    that order, to their values; ``target_axis`` is the name of the axis the gain selects
    (L(1) for a positive gain, L(3) for a negative one), ``target_role`` its role and
    ``target_direction`` that axis as a unit vector in the body frame.
    """

    time: float
    angular_momentum: list[float]
    momentum_norm: float
    energy: float
    initial_energy: float
    relative_energy_drift: float
    servo_work: float
    work_estimate: float
    principal_moments: dict[str, float]
    axis_angles_deg: dict[str, float]
    target_axis: str | None
    target_role: str | None
    target_moment: float | None
    target_direction: list[float] | None
    alignment_deg: float | None
    target_momentum_norm: float | None
    inertia_problem: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields as a dict, for JSON."""
        return asdict(self)

    def format(self) -> str:
        """Human-readable lines for a terminal."""
        lines = [
            f't = {self.time:.3f} s',
            'L = [{:.9f}, {:.9f}, {:.9f}] N·m·s'.format(*self.angular_momentum),
            f'|L| = {self.momentum_norm:.9f} N·m·s',
            (f'H = {self.energy:.12g} J (H0 = {self.initial_energy:.12g} J, relative drift '
             f'{self.relative_energy_drift:+.3e}; servo work {self.servo_work:+.3e} J, '
             f'sampling estimate {self.work_estimate:+.3e} J)'),
            'angle of L to the principal axes: ' + ', '.join(
                f'{name} (I = {self.principal_moments[name]:g} kg·m²) {angle:.4f} deg'
                for name, angle in self.axis_angles_deg.items()),
        ]
        # summarize() sets the target fields together: all None or none
        axis, role, moment = self.target_axis, self.target_role, self.target_moment
        direction, norm = self.target_direction, self.target_momentum_norm
        if axis is not None and role is not None and moment is not None \
                and direction is not None and norm is not None:
            lines.append(
                f'target {axis_label(axis, role, moment)}, '
                'body direction [{:.3f}, {:.3f}, {:.3f}]: '.format(*direction)
                + f'alignment {self.alignment_deg:.4f} deg, |L|/sqrt(2H I) = '
                f'{self.momentum_norm / norm:.9f}')
        if self.inertia_problem is not None:
            lines.append(f'not a physical body: {self.inertia_problem}')
        return '\n'.join(lines)


def _sign_fixed(axis: np.ndarray) -> np.ndarray:
    """The eigenvector with its largest component positive (eigh leaves the sign free)."""
    return axis if axis[np.argmax(np.abs(axis))] > 0 else -axis


def summarize(plant: RigidBodyPlant | GyrostatPlant, gain: float | None = None, *,
              time: float | None = None) -> RunSummary:
    """Summarize ``plant``.

    With the controller's ``gain`` (the law is then ``MetriplecticLaw(plant.inertia,
    gain)``) the target axis is known too.

    ``time`` overrides ``plant.time`` (the nodes count sim time in integer nanoseconds).
    """
    inertia = plant.inertia
    momentum = plant.momentum
    energy = plant.energy
    angles = np.degrees(inertia.axis_angles(momentum))
    law = None if gain is None else MetriplecticLaw(inertia, gain)
    target = None if law is None else law.target
    return RunSummary(
        time=plant.time if time is None else time,
        angular_momentum=momentum.tolist(),
        momentum_norm=float(np.linalg.norm(momentum)),
        energy=energy,
        initial_energy=plant.initial_energy,
        relative_energy_drift=(energy - plant.initial_energy) / plant.initial_energy,
        servo_work=plant.servo_work,
        work_estimate=plant.work_estimate,
        principal_moments=inertia.by_paper_axis(inertia.principal_moments),
        axis_angles_deg=inertia.by_paper_axis(angles),
        target_axis=None if target is None else target.name,
        target_role=None if target is None else target.role,
        target_moment=None if target is None else target.moment,
        target_direction=None if target is None else _sign_fixed(
            inertia.principal_axes[:, target.index]).tolist(),
        alignment_deg=None if target is None else float(angles[target.index]),
        target_momentum_norm=None if law is None else law.target_momentum_norm(energy),
        inertia_problem=inertia.physical_problem,
    )
