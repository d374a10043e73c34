"""The end-of-run summary: final L, |L|, H drift and alignment with the target axis."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from msm_ros.physics.metriplectic import target_axis
from msm_ros.physics.plant import RigidBodyPlant

__all__ = ['RunSummary', 'summarize']


@dataclass(frozen=True)
class RunSummary:
    """What a run ended with (SI units, angles in degrees).

    ``relative_energy_drift`` is (H − H₀)/H₀ as integrated; ``servo_work`` is the work the
    held torque did (equal to H − H₀ up to round-off); ``work_estimate`` is the sampling
    prediction Σ ½h² τ·ω̇ (see :func:`msm_ros.physics.metriplectic.held_torque_work_estimate`).
    ``target_momentum_norm`` is √(2H·I_target), the |L| of the aligned state at this H.
    Axes are indexed like ``principal_moments`` (ascending): for a positive gain the target is
    the last (major) axis, for a negative gain the first (minor); ``target_direction`` is that
    axis as a unit vector in the body frame.
    """

    time: float
    angular_momentum: list[float]
    momentum_norm: float
    energy: float
    initial_energy: float
    relative_energy_drift: float
    servo_work: float
    work_estimate: float
    principal_moments: list[float]
    axis_angles_deg: list[float]
    target_axis: int | None
    target_direction: list[float] | None
    alignment_deg: float | None
    target_momentum_norm: float | None

    def as_dict(self) -> dict:
        return asdict(self)

    def format(self) -> str:
        """Human-readable lines for a terminal."""
        lines = [
            f't = {self.time:.3f} s',
            'L = [{:.9f}, {:.9f}, {:.9f}] N·m·s'.format(*self.angular_momentum),
            f'|L| = {self.momentum_norm:.9f} N·m·s',
            f'H = {self.energy:.12g} J (H0 = {self.initial_energy:.12g} J, relative drift '
            f'{self.relative_energy_drift:+.3e}; servo work {self.servo_work:+.3e} J, '
            f'sampling estimate {self.work_estimate:+.3e} J)',
            'angle of L to the principal axes I = [{:g}, {:g}, {:g}] kg·m²: '.format(
                *self.principal_moments)
            + '[{:.4f}, {:.4f}, {:.4f}] deg'.format(*self.axis_angles_deg),
        ]
        if self.target_axis is not None:
            name = 'major' if self.target_axis == 2 else 'minor'
            lines.append(
                f'target: {name} axis (I = {self.principal_moments[self.target_axis]:g} kg·m², '
                'body direction [{:.3f}, {:.3f}, {:.3f}]): '.format(*self.target_direction)
                + f'alignment {self.alignment_deg:.4f} deg, |L|/sqrt(2H I) = '
                f'{self.momentum_norm / self.target_momentum_norm:.9f}')
        return '\n'.join(lines)


def _sign_fixed(axis: np.ndarray) -> np.ndarray:
    """The eigenvector with its largest component positive (eigh leaves the sign free)."""
    return axis if axis[np.argmax(np.abs(axis))] > 0 else -axis


def summarize(plant: RigidBodyPlant, gain: float | None = None,
              time: float | None = None) -> RunSummary:
    """Summarize ``plant``; with the controller's ``gain`` the target axis is known too.

    ``time`` overrides ``plant.time`` (the nodes count sim time in integer nanoseconds).
    """
    momentum = plant.momentum
    energy = plant.energy
    angles = np.degrees(plant.inertia.axis_angles(momentum))
    axis = None if gain is None else target_axis(plant.inertia, gain)
    return RunSummary(
        time=plant.time if time is None else time,
        angular_momentum=momentum.tolist(),
        momentum_norm=float(np.linalg.norm(momentum)),
        energy=energy,
        initial_energy=plant.initial_energy,
        relative_energy_drift=(energy - plant.initial_energy) / plant.initial_energy,
        servo_work=plant.servo_work,
        work_estimate=plant.work_estimate,
        principal_moments=plant.inertia.principal_moments.tolist(),
        axis_angles_deg=angles.tolist(),
        target_axis=axis,
        target_direction=None if axis is None else _sign_fixed(
            plant.inertia.principal_axes[:, axis]).tolist(),
        alignment_deg=None if axis is None else float(angles[axis]),
        target_momentum_norm=None if axis is None else math.sqrt(
            2.0 * energy * plant.inertia.principal_moments[axis]),
    )
