# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Plant, batch and torque-law runs whose bits are pinned (test/physics/kernel_reference.json).

Each run returns every float it produced, in order; :func:`digests` hashes their IEEE bytes, so
a change of any bit in any step shows. The pinned digests were taken with the pure-Python
implementation the compiled kernels replaced.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable

import numpy as np

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import RigidBodyBatch, RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])
TILTED = InertiaTensor.from_values([[4.0, 0.3, -0.2], [0.3, 2.0, 0.1], [-0.2, 0.1, 1.0]])


def _plant_state(plant: RigidBodyPlant) -> list[float]:
    return [*plant.momentum.tolist(), *plant.quaternion, plant.servo_work, plant.work_estimate]


def closed_loop(inertia: InertiaTensor, dt: float, periods: int, stages: int = 2,
                gain: float = 0.1) -> list[float]:
    """The MSM torque (float path) held over 0.1 s periods on one plant."""
    law = MetriplecticLaw(inertia, gain)
    plant = RigidBodyPlant(inertia, np.array([1.0, 0.1, 0.1]), dt, GaussLegendre(stages))
    out: list[float] = []
    for _ in range(periods):
        torque = law.torque_floats(plant.angular_velocity.tolist())
        out += torque
        plant.advance(np.array(torque), 0.1)
        out += _plant_state(plant)
    return out


def random_torques(inertia: InertiaTensor, stages: int, periods: int) -> list[float]:
    """Random held torques, 3 substeps per period."""
    rng = np.random.default_rng(stages)
    plant = RigidBodyPlant(inertia, rng.normal(size=3), 0.04, GaussLegendre(stages))
    out: list[float] = []
    for _ in range(periods):
        plant.advance(0.05 * rng.normal(size=3), 0.1)
        out += _plant_state(plant)
    return out


def newton_fallback() -> list[float]:
    """Steps too long for the fixed point: Newton finishes them."""
    plant = RigidBodyPlant(PAPER, np.array([3.0, 2.0, 1.0]), 1.0)
    out: list[float] = []
    for k in range(20):
        plant.advance(np.array([0.01 * k, 0.0, -0.02]), 1.0)
        out += _plant_state(plant)
    return out


def batch(bodies: int, periods: int, attitude: bool) -> list[float]:
    """B bodies under their batch MSM torques (dt 0.05 s, period 0.1 s)."""
    rng = np.random.default_rng(bodies)
    inertia = InertiaTensor.principal(np.array([10.0, 5.0, 1.0]) * rng.uniform(0.8, 1.2,
                                                                               (bodies, 3)))
    law = MetriplecticLaw(inertia, rng.uniform(-0.2, 0.2, bodies))
    momentum = np.array([1.0, 0.2, 0.1]) + 0.2 * rng.normal(size=(bodies, 3))
    momentum[0] = [3.0, 2.0, 1.0]  # with a long step below: the Newton hand-over
    plant = RigidBodyBatch(inertia, momentum, 0.05, attitude=attitude)
    out: list[float] = []
    for _ in range(periods):
        torque = law.torque(plant.angular_velocity)
        out += torque.ravel().tolist()
        plant.advance(torque, 0.1)
        out += plant.momentum.ravel().tolist() + plant.quaternion.ravel().tolist()
    long = RigidBodyBatch(inertia, momentum, 1.0)
    long.advance(np.zeros((bodies, 3)), 1.0)
    return out + long.momentum.ravel().tolist()


def torques() -> list[float]:
    """The MSM torque on floats (full and diagonal σ) and of batches above and below 64 rows."""
    rng = np.random.default_rng(7)
    out: list[float] = []
    for inertia in (PAPER, TILTED):
        law = MetriplecticLaw(inertia, 0.15)
        for omega in rng.normal(size=(50, 3)).tolist():
            out += law.torque_floats(omega)
    for bodies in (30, 100):
        inertia = InertiaTensor.principal(rng.uniform(1.0, 10.0, (bodies, 3)))
        law = MetriplecticLaw(inertia, rng.uniform(-0.2, 0.2, bodies))
        out += law.torque(rng.normal(size=(bodies, 3))).ravel().tolist()
    return out


def gyro_samples() -> list[float]:
    """The exact gyro's ω = σ⁻¹L and quaternion after random held torques (full and diagonal σ)."""
    rng = np.random.default_rng(11)
    out: list[float] = []
    for inertia in (PAPER, TILTED):
        plant = RigidBodyPlant(inertia, rng.normal(size=3), 0.05)
        for _ in range(40):
            plant.advance(0.05 * rng.normal(size=3), 0.1)
            omega, quaternion = plant.gyro_floats()
            out += [*omega, *quaternion]
        plant.momentum = rng.normal(size=3)  # assigned between steps: the sample reads it
        out += plant.gyro_floats()[0]
    return out


RUNS: dict[str, Callable[[], list[float]]] = {
    'closed_loop_paper': lambda: closed_loop(PAPER, 0.1, 400),
    'closed_loop_paper_substeps': lambda: closed_loop(PAPER, 0.03, 200),
    'closed_loop_tilted': lambda: closed_loop(TILTED, 0.1, 200, gain=-0.1),
    'random_tilted_gl1': lambda: random_torques(TILTED, 1, 60),
    'random_tilted_gl2': lambda: random_torques(TILTED, 2, 60),
    'random_tilted_gl3': lambda: random_torques(TILTED, 3, 60),
    'newton_fallback': newton_fallback,
    'batch_attitude': lambda: batch(40, 60, True),
    'batch_large': lambda: batch(150, 20, False),
    'torques': torques,
    'gyro_samples': gyro_samples,
}


def digest(values: list[float]) -> str:
    """sha256 of the IEEE-754 bytes of ``values``."""
    return hashlib.sha256(np.array(values, dtype=np.float64).tobytes()).hexdigest()


def digests() -> dict[str, str]:
    """Every run's digest."""
    return {name: digest(run()) for name, run in RUNS.items()}
