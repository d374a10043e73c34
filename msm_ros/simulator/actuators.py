# SPDX-License-Identifier: Apache-2.0
"""The simulator's actuators (pure, no rclpy): joint commands or a dipole in, body torque out.

The simulator parameter ``actuation`` says what drives the body: ``wrench`` (the body
torque, N·m), ``motors`` (``joint_commands`` through the simulator's own
:class:`MotorModel`, each motor clipping on its own), ``wheels`` (``joint_commands`` as
reaction-wheel motor torques, :mod:`msm_ros.simulator.wheels`) or ``magnetorquer`` (a dipole
m, A·m², body frame, in the true field of :class:`FieldModel`: τ = m × B_true, eq.
tau.servo.L extended in :mod:`msm_ros.servo.magnetorquer`). A bad command raises
:class:`CommandFault` and applies nothing. :class:`FieldModel` also gives the ``imu/mag``
sample, tesla, sensor frame, from the dipole or the orbit table of ``orbit``/``field_model``
(:mod:`msm_ros.simulator.space`). Details: docs/actuation.md#through-ros.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msm_ros.environment.geomagnetic import DipoleOrbitField, rotate_inverse
from msm_ros.environment.orbit_table import OrbitTable
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.allocation import ActuatorSet, actuator_config
from msm_ros.servo.limits import limit_norm
from msm_ros.servo.sensor import Mounting
from msm_ros.simulator.space import environment_from_parameters
from msm_ros.typing import Array, Vector3

__all__ = ['ACTUATIONS', 'CommandFault', 'MotorModel', 'FieldModel', 'dipole_command_torque',
           'ActuatorModel', 'friction_power', 'friction_energy_decay_time']

#: The values of the simulator parameter ``actuation``.
ACTUATIONS = ('wrench', 'motors', 'magnetorquer', 'wheels')


class CommandFault(enum.Enum):
    """Why an actuator command was refused (nothing applied)."""

    WRONG_LENGTH = 'wrong_length'    # efforts and names do not match the joints in number
    UNKNOWN_JOINT = 'unknown_joint'  # a name that is not one of joints (or repeated)
    NON_FINITE = 'non_finite'
    WRONG_FRAME = 'wrong_frame'      # a dipole not in the body frame


class MotorModel:
    """The simulator's torque motors: ``joints`` (names), their :class:`ActuatorSet`."""

    def __init__(self, joints: Sequence[str], actuators: ActuatorSet) -> None:
        self.joints = tuple(joints)
        self.actuators = actuators
        self._index = {name: i for i, name in enumerate(self.joints)}
        self.clipped = 0  # commands a motor clipped at its own limit, so far

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> MotorModel:
        """Build the motor model of parsed simulator parameters.

        ``joints``, ``actuator_axes``, ``actuator_limits``; ConfigError when they disagree
        (:func:`~msm_ros.servo.allocation.actuator_config`).
        """
        config = actuator_config({**values, 'available': []})
        return cls(config.joints, config.actuators)

    def efforts(self, names: Sequence[str], efforts: Sequence[float]
                ) -> tuple[Array | None, CommandFault | None, str]:
        """One JointState's efforts in ``joints`` order: (u, None, '') or (None, fault, reason).

        ``names`` may be empty (then ``efforts`` are in ``joints`` order) or name every
        joint once, in any order.
        """
        count = len(self.joints)
        if len(efforts) != count or (names and len(names) != count):
            return None, CommandFault.WRONG_LENGTH, (
                f'joint_commands needs {count} efforts for joints {list(self.joints)}, got '
                f'{len(efforts)} efforts and {len(names)} names')
        u = np.asarray(efforts, dtype=float)
        if names:
            order = [self._index.get(name, -1) for name in names]
            if -1 in order or len(set(order)) != count:
                return None, CommandFault.UNKNOWN_JOINT, (
                    f'joint_commands names {list(names)} are not the joints '
                    f'{list(self.joints)}')
            u = u[np.argsort(order)]
        if not np.all(np.isfinite(u)):
            return None, CommandFault.NON_FINITE, f'non-finite joint_commands {u.tolist()}'
        return u, None, ''

    def torque(self, names: Sequence[str], efforts: Sequence[float]
               ) -> tuple[Vector3 | None, CommandFault | None, str]:
        """The body torque (N·m) of one JointState (:meth:`efforts`) through the motors."""
        u, fault, reason = self.efforts(names, efforts)
        if u is None:
            return None, fault, reason
        applied, clipped = self.actuators.applied_torque(u)
        self.clipped += int(np.count_nonzero(clipped))
        x, y, z = applied.tolist()
        return (x, y, z), None, ''


def dipole_command_torque(frame_id: str, body_frame: str, dipole: Sequence[float],
                  field: Sequence[float]) -> tuple[Vector3 | None, CommandFault | None, str]:
    """τ = m × B (N·m) of a body-frame dipole m (A·m²) in the true field B (T, body frame).

    (None, fault, reason) for a dipole in another frame or a non-finite one.
    """
    if frame_id != body_frame:
        return None, CommandFault.WRONG_FRAME, (
            f'dipole frame_id {frame_id!r} is not the body frame {body_frame!r}')
    mx, my, mz = dipole
    if not math.isfinite(mx + my + mz):
        return None, CommandFault.NON_FINITE, f'non-finite dipole {list(dipole)}'
    bx, by, bz = field
    return (my * bz - mz * by, mz * bx - mx * bz, mx * by - my * bx), None, ''


class FieldModel:
    """The geomagnetic field seen by the body, and what a magnetometer reports of it.

    Args:
        orbit: the field along the orbit (ECI, T).
        mounting: R, sensor → body (the IMU's ``sensor_to_body``).
        noise_std: white noise per sample and axis, T. bias: T, sensor frame.
        rng: the noise generator.
    """

    def __init__(self, orbit: DipoleOrbitField | OrbitTable, mounting: Mounting, *,
                 noise_std: float = 0.0,
                 bias: Sequence[float] = (0.0, 0.0, 0.0),
                 rng: np.random.Generator | None = None) -> None:
        self.orbit = orbit
        self.mounting = mounting
        self.noise_std = noise_std
        self.bias = np.array(bias, dtype=float)
        self.rng = rng if rng is not None else np.random.default_rng()

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], rng: np.random.Generator | None = None,
                        orbit: DipoleOrbitField | OrbitTable | None = None) -> FieldModel:
        """Build the field model of parsed simulator parameters, or along ``orbit`` if given.

        ``orbit_altitude`` m, ``orbit_inclination`` and ``dipole_tilt`` in degrees,
        ``field_strength`` T, ``mag_noise_std``, ``mag_bias``, ``sensor_to_body``.
        """
        if orbit is None:
            orbit = environment_from_parameters(values)
        return cls(orbit, values['sensor_to_body'], noise_std=values['mag_noise_std'],
                   bias=values['mag_bias'], rng=rng)

    def true_field(self, time: float, quaternion: Sequence[float]) -> Vector3:
        """B_true in the body frame, T, at ``time`` (s).

        ``attitude`` is the body → ECI attitude (unit quaternion x, y, z, w).
        """
        x, y, z, w = quaternion
        return rotate_inverse((x, y, z, w), self.orbit.inertial(time).tolist())

    def measure(self, field_body: Sequence[float]) -> Vector3:
        """The magnetometer sample of B_true (body frame, T): sensor frame, bias, noise."""
        measured = self.mounting.to_sensor(np.asarray(field_body, dtype=float)) + self.bias
        if self.noise_std:
            measured = measured + self.rng.normal(0.0, self.noise_std, 3)
        x, y, z = measured.tolist()
        return x, y, z


def friction_power(omega: Array, friction: float) -> float:
    """Power of viscous friction τ_f = −c ω: dH/dt = τ_f·ω = −c|ω|², W."""
    return -friction * float(omega @ omega)


def friction_energy_decay_time(inertia: InertiaTensor, friction: float, axis: int = 2) -> float:
    """e-folding time I/(2c), s, of H under friction while spinning about ``axis``."""
    return float(inertia.principal_moments[axis]) / (2.0 * friction) if friction else math.inf


@dataclass(kw_only=True)
class ActuatorModel:
    """Commanded → applied torque of a real actuator, per control period.

    Args:
        torque_limit: saturation of |τ|, N·m (0 = none), applied by norm.
        time_constant: first-order lag T, s (0 = none); over a held period h the
            applied torque moves by (1 − e^(−h/T)) toward the command.
        friction: viscous friction coefficient c, N·m·s (0 = none), τ_f = −c ω.
    """

    torque_limit: float = 0.0
    time_constant: float = 0.0
    friction: float = 0.0
    applied: Array = field(default_factory=lambda: np.zeros(3))

    @property
    def ideal(self) -> bool:
        """No saturation, lag or friction."""
        return not (self.torque_limit or self.time_constant or self.friction)

    def apply(self, command: Array, omega: Array, period: float) -> Array:
        """The torque held over the next ``period`` s for ``command`` at body rate ω."""
        command, _ = limit_norm(command, self.torque_limit)
        if self.time_constant:
            keep = math.exp(-period / self.time_constant)
            self.applied = command + (self.applied - command) * keep
        else:
            self.applied = command
        return self.applied - self.friction * omega if self.friction else self.applied
