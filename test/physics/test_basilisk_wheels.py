# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Cross-check of the gyrostat against Basilisk's reactionWheelStateEffector (extra ``bsk``).

Same body (a physical one: Basilisk refuses the paper's σ = (10, 5, 1)), wheels and held
motor torques; body rate and wheel speeds after 100 s agree to 1e-6.
"""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.physics.rigid_body import InertiaTensor

pytest.importorskip('Basilisk', reason='Basilisk (pip install bsk, the extra "basilisk") '
                    'is not installed here')

HUB = np.diag([900.0, 800.0, 600.0])  # kg·m², Basilisk's examples
_C = 1.0 / np.sqrt(3.0)
AXES = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [_C, _C, _C]])
JS = 0.159  # kg·m² (Honeywell HR16)
SPEEDS = np.array([100.0, -200.0, 300.0, 50.0])  # rad/s
TORQUES = [0.1, -0.05, 0.08, 0.02]  # N·m
OMEGA = np.array([0.01, -0.02, 0.03])  # rad/s
DT, DURATION = 0.01, 100.0


def _basilisk() -> tuple[np.ndarray, np.ndarray]:
    from Basilisk.architecture import messaging
    from Basilisk.simulation import reactionWheelStateEffector, spacecraft
    from Basilisk.utilities import SimulationBaseClass, macros, simIncludeRW

    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess('process').addTask(sim.CreateNewTask('task', macros.sec2nano(DT)))
    craft = spacecraft.Spacecraft()
    craft.hub.mHub = 750.0
    craft.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
    craft.hub.IHubPntBc_B = HUB.tolist()
    craft.hub.omega_BN_BInit = [[v] for v in OMEGA]
    factory = simIncludeRW.rwFactory()
    for axis, speed in zip(AXES, SPEEDS, strict=True):
        factory.create('custom', axis.tolist(), Js=JS, Omega=float(speed / macros.RPM),
                       useMaxTorque=False)
    wheels = reactionWheelStateEffector.ReactionWheelStateEffector()
    factory.addToSpacecraft('wheels', wheels, craft)
    command = messaging.ArrayMotorTorqueMsgPayload()
    command.motorTorque = TORQUES
    message = messaging.ArrayMotorTorqueMsg().write(command)
    wheels.rwMotorCmdInMsg.subscribeTo(message)
    sim.AddModelToTask('task', wheels, 2)
    sim.AddModelToTask('task', craft, 1)
    state, speeds = craft.scStateOutMsg.recorder(), wheels.rwSpeedOutMsg.recorder()
    sim.AddModelToTask('task', state)
    sim.AddModelToTask('task', speeds)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(DURATION))
    sim.ExecuteSimulation()
    return np.array(state.omega_BN_B[-1]), np.array(speeds.wheelSpeeds[-1][:len(AXES)])


def test_gyrostat_matches_basilisk_reaction_wheels_over_100_s():
    omega, speeds = _basilisk()
    wheels = WheelSet.from_values(AXES.T, JS)
    # σ without the wheels' spin inertia: Basilisk's hub inertia includes J_s ĝĝᵀ
    matrix = HUB - sum(JS * np.outer(g, g) for g in AXES)
    sigma = InertiaTensor.from_values(matrix)
    plant = GyrostatPlant(sigma, wheels, WheelLimits.from_values(4, torque=1e3, speed=1e6),
                          matrix @ OMEGA, SPEEDS, DT)
    for _ in range(int(round(DURATION / 1.0))):
        plant.advance(TORQUES, 1.0)
    assert np.max(np.abs(plant.speeds - SPEEDS)) > 1.0  # the torques did spin them
    np.testing.assert_allclose(plant.angular_velocity, omega, rtol=0.0, atol=1e-6)
    np.testing.assert_allclose(plant.speeds, speeds, rtol=0.0, atol=1e-6)
