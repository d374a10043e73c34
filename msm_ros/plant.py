"""The simulated plant: a free rigid body under a torque held over each control period.

:class:`RigidBodyPlant` advances L (eq. MPdotL with the servo term replaced by the applied,
held torque) with Gauss–Legendre steps and the attitude with the Magnus increment, and
keeps an exact energy audit: with H quadratic, Gauss–Legendre gives
H(t+h) − H(t) = h Σ b_i τ·ω(Y_i) to round-off, so ``servo_work`` accounts for every joule
that the held torque put in or took out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from msm_ros.attitude import gauss2_from_collocation, magnus_increment
from msm_ros.integrators import GaussLegendre, VectorField
from msm_ros.metriplectic import HeldTorqueField, held_torque_work_estimate
from msm_ros.rigid_body import InertiaTensor, as_vector3

__all__ = ['RigidBodyPlant', 'substeps']

Array = NDArray[np.float64]


def substeps(period: float, max_step: float) -> tuple[int, float]:
    """Split ``period`` into the fewest equal steps no longer than ``max_step`` (1e-9 slack)."""
    count = max(1, math.ceil(period / max_step - 1e-9))
    return count, period / count


@dataclass
class RigidBodyPlant:
    """State and integrator of the simulated body; time in s, L in N·m·s.

    Args:
        inertia: σ in the body frame.
        momentum: initial body angular momentum L(0).
        max_step: the integration step bound dt, s.
        method: the Gauss–Legendre method (2 stages, order 4, by default).
    """

    inertia: InertiaTensor
    momentum: Array
    max_step: float
    method: GaussLegendre = field(default_factory=GaussLegendre)
    time: float = 0.0
    attitude: Rotation = field(default_factory=Rotation.identity)
    servo_work: float = 0.0
    work_estimate: float = 0.0

    def __post_init__(self) -> None:
        self.momentum = as_vector3(self.momentum, 'initial_angular_momentum')
        if not self.max_step > 0.0:
            raise ValueError(f'dt must be > 0 s, got {self.max_step}')
        self.initial_energy = float(self.inertia.hamiltonian(self.momentum))

    @property
    def angular_velocity(self) -> Array:
        return self.inertia.angular_velocity(self.momentum)

    @property
    def energy(self) -> float:
        return float(self.inertia.hamiltonian(self.momentum))

    def advance(self, torque: ArrayLike, period: float) -> None:
        """Integrate ``period`` s with the body torque τ (N·m) held constant."""
        torque = np.asarray(torque, dtype=float)
        self.work_estimate += float(held_torque_work_estimate(
            self.momentum, torque, self.inertia, period))
        self.integrate(HeldTorqueField(self.inertia, torque), period, torque)

    def integrate(self, f: VectorField, period: float, torque: Array | None = None) -> None:
        """Integrate L' = f(L) over ``period`` s, updating attitude and, given τ, the audit."""
        count, h = substeps(period, self.max_step)
        method = self.method
        for _ in range(count):
            start = self.momentum
            step = method.step(f, start, h)
            omegas = self.inertia.angular_velocity(step.stages)
            if torque is not None:
                self.servo_work += h * float(method.weights @ (omegas @ torque))
            gauss = self.inertia.angular_velocity(
                gauss2_from_collocation(start, method.nodes, step.stages))
            self.attitude = self.attitude * magnus_increment(gauss[0], gauss[1], h)
            self.momentum = step.y
        self.time += period
