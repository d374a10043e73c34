# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's reaction wheels (pure, no rclpy): ``actuation: wheels``.

``joint_commands`` (sensor_msgs/JointState, ``effort`` = motor torque u, N·m, per joint)
drive the gyrostat (:class:`~msm_ros.physics.gyrostat.GyrostatPlant`, eq. MPdotL with the
servo torque made by wheels); the plant applies Basilisk's rules (u_max clip, no torque
past Ω_max, power limit, Coulomb and viscous friction). ``joint_states`` reports per wheel
position = angle (rad), velocity = Ω relative to the body (rad/s), effort = the motor
torque applied after the limits (N·m). Derivation: docs/actuation.md, "Reaction wheels".
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from msm_ros.physics.gyrostat import GyrostatPlant, WheelLimits, WheelSet
from msm_ros.servo.allocation import actuator_config
from msm_ros.simulator.actuators import MotorModel

__all__ = ['WheelState', 'wheel_plant', 'wheel_joints', 'wheel_state', 'wheel_report']

#: One joint_states sample: names, positions (rad), velocities (rad/s), efforts (N·m).
WheelState = tuple[tuple[str, ...], list[float], list[float], list[float]]


def wheel_joints(values: Mapping[str, Any]) -> MotorModel:
    """The joints and their command parsing (the spin axes as ``actuator_axes``).

    Raises:
        ConfigError: the counts disagree.
    """
    config = actuator_config({**values, 'available': []})
    return MotorModel(config.joints, config.actuators)


def wheel_plant(values: Mapping[str, Any]) -> GyrostatPlant:
    """The gyrostat of parsed simulator parameters.

    Reads ``inertia``, ``joints``, ``actuator_axes``, ``actuator_limits``, ``wheel_*``,
    ``initial_wheel_speeds`` and ``dt``.
    """
    joints = wheel_joints(values)
    count = len(joints.joints)
    wheels = WheelSet.from_values(joints.actuators.axes, _per_wheel(values['wheel_inertia']))
    limits = WheelLimits.from_values(
        count, torque=joints.actuators.limits, speed=_per_wheel(values['wheel_speed_limit']),
        power=_per_wheel(values['wheel_power_limit']),
        coulomb=_per_wheel(values['wheel_friction_coulomb']),
        viscous=_per_wheel(values['wheel_friction_viscous']))
    speeds = _per_wheel(values['initial_wheel_speeds'])
    return GyrostatPlant(values['inertia'], wheels, limits,
                         np.array(values['initial_angular_momentum']),
                         np.full(count, speeds[0]) if len(speeds) == 1 else speeds,
                         values['dt'])


def _per_wheel(values: Any) -> list[float]:
    """A list parameter (N values or one for all) as floats; counts are checked downstream."""
    return [float(v) for v in values]


def wheel_state(plant: GyrostatPlant, joints: tuple[str, ...]) -> WheelState:
    """The joint_states sample of the plant's current state."""
    return (joints, plant.angles.tolist(), plant.speeds.tolist(), plant.applied.tolist())


def wheel_report(plant: GyrostatPlant) -> dict[str, Any]:
    """The wheels' part of the end-of-run summary (SI units)."""
    initial = plant.initial_inertial_momentum
    drift = plant.inertial_momentum - initial
    return {
        'wheel_speeds': plant.speeds.tolist(),
        'peak_wheel_speeds': plant.peak_speeds.tolist(),
        'motor_work': plant.motor_work,
        'motor_energy': plant.motor_energy,
        'friction_work': plant.friction_work,
        'wheel_energy': plant.wheel_energy,
        'limited_commands': plant.limited,
        'total_momentum': plant.total_momentum.tolist(),
        'inertial_momentum_drift': float(np.linalg.norm(drift)),
        'relative_inertial_momentum_drift': float(np.linalg.norm(drift)
                                                  / max(np.linalg.norm(initial), 1e-300)),
    }
