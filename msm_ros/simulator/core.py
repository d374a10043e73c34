# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's body (pure, no rclpy): plant, gyro model, actuator and IMU delay.

:class:`SimulatorCore` is what the ``simulator`` node advances: the free rigid body
(eq. MPdotL, :class:`~msm_ros.physics.plant.RigidBodyPlant`, or the canonical model of
eq022) under a torque held for one sample period, seen through the gyro model
(:class:`~msm_ros.servo.sensor.GyroModel`: mounting, bias, noise, quantization, dropout)
and the transport delay, driven through the actuator model
(:class:`~msm_ros.servo.limits.ActuatorModel`). Stamps are sim time in ns; ω is rad/s
in the sensor frame, the attitude that of the sensor frame in the inertial frame.

The options are off by default and work in both modes of the node, except
:data:`REALTIME_ONLY`: lockstep pairs every sample with its wrench, so a lost or late
sample would only stall it for ``lockstep_timeout``. With ``imu_rate`` each sample period
is 1/``imu_rate`` s of sim time with the latest torque held; ``latency`` is rounded to
whole IMU periods.

``actuation`` (:mod:`msm_ros.simulator.actuators`) says what the command is: the body
torque of ``wrench``, ``motors`` (joint commands through the simulator's own motor model)
or ``magnetorquer`` (a dipole m in the true field B of the orbit model: τ = m × B_true,
B_true taken at the state the sample was measured in and held with m over the period).
The field sample is neither delayed nor dropped. The orbit, the field model and the
disturbance torques (:mod:`msm_ros.simulator.space`) are the plant's: the disturbances are
taken at the start of each period and held with the command.

Command timeout (realtime only; lockstep pairs each sample with its command and steps with
zero torque after ``lockstep_timeout``): the latest command is held, but not forever. When
none has been taken for ``wrench_timeout`` s of wall time (a steady clock, times passed in),
the held torque drops to zero, once per silence, counted in :attr:`SimulatorCore.
command_timeouts`; the next command is held again (:meth:`SimulatorCore.hold_command`,
:meth:`SimulatorCore.poll`). This is what ros2_control's controllers do with a
stale command: diff_drive_controller zeroes its stored ``cmd_vel`` in ``update()`` once the
command's age exceeds ``cmd_vel_timeout`` (default 0.5 s, "timeout after which input command
on cmd_vel topic is considered staled"; ros-controls/ros2_controllers,
diff_drive_controller/src/diff_drive_controller_parameter.yaml). The age here is measured
on reception by the steady clock, not from the stamp: stamps are sim time. A crashed or
hung controller then leaves a free rigid body (eq. MPdotL with τ = 0: L, H and |L|²
conserved), not a body spun on by a stale torque that does work at every step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from msm_ros.errors import ConfigError
from msm_ros.law.canonical import CanonicalPlant
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.servo.core import NodeCore, Watchdog, WatchdogState
from msm_ros.servo.sensor import DelayLine, GyroModel
from msm_ros.simulator.actuators import (
    ActuatorModel,
    CommandFault,
    FieldModel,
    MotorModel,
    dipole_command_torque,
)
from msm_ros.simulator.lockstep import Lockstep
from msm_ros.simulator.space import (
    body_disturbance,
    disturbances_from_parameters,
    environment_from_parameters,
)
from msm_ros.simulator.summary import RunSummary, summarize
from msm_ros.typing import Vector3
from msm_ros.units import NS_PER_S

__all__ = ['ImuSample', 'SimulatorCore', 'REALTIME_ONLY']


#: Options that need mode realtime: lockstep pairs every sample with its wrench, so a lost
#: or late sample would only stall it for lockstep_timeout.
REALTIME_ONLY = ('imu_rate', 'dropout_probability', 'latency')


class ImuSample(NamedTuple):
    """One published gyro sample: stamp (ns), ω (rad/s, sensor frame), quaternion x, y, z, w."""

    stamp_ns: int
    omega: Sequence[float]
    quaternion: Sequence[float]


def _seconds_to_ns(seconds: float) -> int:
    return int(round(seconds * NS_PER_S))


class SimulatorCore(NodeCore):
    """The body of the parsed simulator parameters ``values`` (``simulator_specs()``).

    Raises:
        ConfigError: a realtime-only option (:data:`REALTIME_ONLY`) with ``lockstep``.
    """

    def __init__(self, values: Mapping[str, Any], *, lockstep: bool) -> None:
        super().__init__()
        realtime_only = [name for name in REALTIME_ONLY if values[name]]
        if lockstep and realtime_only:
            raise ConfigError(f'{", ".join(realtime_only)} need mode realtime (lockstep pairs '
                              'every sample with its wrench)')
        plant = CanonicalPlant if values['model'] == 'canonical' else RigidBodyPlant
        self.plant = plant(values['inertia'], np.array(values['initial_angular_momentum']),
                           values['dt'])
        period = 1.0 / values['imu_rate'] if values['imu_rate'] else values['control_period']
        self.period_ns = _seconds_to_ns(period)
        self.end_ns = _seconds_to_ns(values['duration'])
        self.gyro = GyroModel(values['sensor_to_body'], noise_std=values['gyro_noise_std'],
                              bias=np.array(values['gyro_bias']),
                              quantization=values['gyro_quantization'],
                              dropout_probability=values['dropout_probability'],
                              rng=np.random.default_rng(values['seed']))
        self.actuator = ActuatorModel(torque_limit=values['actuator_torque_limit'],
                                      time_constant=values['actuator_time_constant'],
                                      friction=values['viscous_friction'])
        self._ideal_actuator = self.actuator.ideal  # the options are read-only: decided once
        self._exact_gyro = self.gyro.exact
        self._delay: DelayLine[ImuSample] = DelayLine(round(values['latency'] / period))
        self.sim_ns = 0
        self.steps = 0
        self.dropped = 0
        self.torque = (0.0, 0.0, 0.0)
        self.actuation: str = values['actuation']
        self.body_frame: str = values['body_frame_id']
        self.motors = (MotorModel.from_parameters(values) if self.actuation == 'motors'
                       else None)
        #: the orbit and its field (inertial frame), for the magnetorquer and the disturbances
        self.environment = environment_from_parameters(values)
        self.disturbances = disturbances_from_parameters(values)
        self._disturbance_rng = np.random.default_rng([values['seed'], 2])
        self.field = (FieldModel.from_parameters(values, np.random.default_rng(
            [values['seed'], 1]), self.environment) if self.actuation == 'magnetorquer'
            else None)
        self.true_field: Vector3 = (0.0, 0.0, 0.0)  # B at the current state, T, body frame
        self.dipole: Vector3 = (0.0, 0.0, 0.0)  # the latest dipole, A·m², body frame
        self.command_faults: dict[CommandFault, int] = dict.fromkeys(CommandFault, 0)
        self.rejected_frames = 0  # wrenches not in the body frame
        self.malformed = 0  # bytes that were no command message (WrenchStamped, ...)
        #: realtime: the age limit of the held command (``timeout`` = wrench_timeout, s of
        #: a steady clock; 0 holds it forever); ``trips`` = :attr:`command_timeouts`
        self.command_watchdog = Watchdog(values['wrench_timeout'])
        #: (frame_id, values) of one decoded command sample of ``actuation`` → (body torque
        #: τ, N·m, or None, reason): :meth:`take_wrench`, :meth:`joint_torque` of (names,
        #: efforts) or :meth:`take_dipole`
        self.take_command: Callable[[str, Sequence[Any]], tuple[Vector3 | None, str]] = {
            'motors': lambda _, values: self.joint_torque(*values),
            'magnetorquer': self.take_dipole}.get(self.actuation, self.take_wrench)

    @property
    def done(self) -> bool:
        """True once ``duration`` (if any) is reached."""
        return bool(self.end_ns) and self.sim_ns >= self.end_ns

    def measure(self) -> ImuSample | None:
        """The gyro sample of the current state to publish now: None when it is lost
        (dropout) or still in the delay line."""
        gyro, plant = self.gyro, self.plant
        omega: Sequence[float]
        if self._exact_gyro:  # ω = σ⁻¹L on floats: no numpy per sample
            omega = plant.inertia.angular_velocity_floats(plant.momentum.tolist())
        else:
            measured = gyro.measure(plant.angular_velocity)
            if measured is None:
                self.dropped += 1
                return None
            omega = measured.tolist()
        if gyro.mounting.identity:  # the plant's own quaternion: no Rotation per sample
            quaternion = plant.quaternion
        else:
            quaternion = (plant.attitude * gyro.mounting.rotation).as_quat().tolist()
        return self._delay.push(ImuSample(self.sim_ns, omega, quaternion))

    def measure_field(self) -> Vector3 | None:
        """With ``actuation: magnetorquer``: B_true of the current state (kept for the
        dipole torque) and the magnetometer sample of it to publish now (T, sensor frame;
        :class:`~msm_ros.simulator.actuators.FieldModel`); else None."""
        if self.field is None:
            return None
        self.true_field = self.field.true_field(self.sim_ns / NS_PER_S, self.plant.quaternion)
        if self.orbit_stopped is not None:  # no sample, no field torque: never a NaN on imu/mag
            self.true_field = (0.0, 0.0, 0.0)
            return None
        return self.field.measure(self.true_field)

    @property
    def orbit_stopped(self) -> str | None:
        """Why the orbit stopped (a propagator error mid-run), else None."""
        return getattr(self.environment, 'stopped', None)

    def joint_torque(self, names: Sequence[str], efforts: Sequence[float]
                     ) -> tuple[Vector3 | None, str]:
        """The body torque of one joint_commands sample through the motor model, or
        (None, reason) for a refused one (counted in :attr:`command_faults`)."""
        if self.motors is None:
            raise ConfigError(f'joint_commands need actuation motors, not {self.actuation}')
        torque, fault, reason = self.motors.torque(names, efforts)
        if fault is not None:
            self.command_faults[fault] += 1
        return torque, reason

    def take_dipole(self, frame_id: str, dipole: Sequence[float]) -> tuple[Vector3 | None, str]:
        """Hold the dipole m (A·m², body frame): its torque m × B_true (N·m) at the current
        state, or (None, reason) for a refused one (counted in :attr:`command_faults`)."""
        torque, fault, reason = dipole_command_torque(frame_id, self.body_frame, dipole,
                                              self.true_field)
        if fault is not None:
            self.command_faults[fault] += 1
        else:
            x, y, z = dipole
            self.dipole = (x, y, z)
        return torque, reason

    def take_wrench(self, frame_id: str, torque: Sequence[float]
                    ) -> tuple[Vector3 | None, str]:
        """The body torque τ (N·m) of one ``wrench`` sample, or (None, reason) for one not
        in the body frame (counted in :attr:`rejected_frames`) or a non-finite one (counted
        in :attr:`command_faults` as non_finite)."""
        if frame_id != self.body_frame:
            self.rejected_frames += 1
            return None, (f'frame_id {frame_id!r} is not the body frame {self.body_frame!r} '
                          '(torque must be given in body axes)')
        x, y, z = torque
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            self.command_faults[CommandFault.NON_FINITE] += 1
            return None, 'non-finite torque'
        return (x, y, z), ''

    def malformed_command(self, reason: str) -> tuple[None, str]:
        """Bytes that are no command message (``reason``: what the decoder found):
        (None, reason), counted in :attr:`malformed`."""
        self.malformed += 1
        return None, f'malformed: {reason}'

    @property
    def command_timeouts(self) -> int:
        """realtime: silences in which the held torque dropped to zero (wrench_timeout)."""
        return self.command_watchdog.trips

    def hold_command(self, torque: Vector3, *, now: float) -> str | None:
        """realtime: hold the body torque τ (N·m) of a command taken at ``now`` (s, steady
        clock) until the next one or :meth:`poll`; returns a line for the log
        when it ends a silence in which the held torque had dropped to zero, else None."""
        resumed = self.command_watchdog.state is WatchdogState.TIMED_OUT
        self.torque = torque
        self.command_watchdog.feed(now)
        if not resumed:
            return None
        return f'command resumed at t = {self.sim_ns / NS_PER_S:.3f} s'

    def poll(self, now: float) -> str | None:
        """realtime, before each step: once no command has been held for ``wrench_timeout``
        s (> 0) at ``now`` (s, steady clock), drop the held torque (and dipole) to zero,
        count it and return a line for the log; once per silence, else None."""
        watchdog = self.command_watchdog
        if not watchdog.timeout or not watchdog.poll(now):
            return None
        self.torque = self.dipole = (0.0, 0.0, 0.0)
        return (f'no command for {watchdog.timeout} s at t = {self.sim_ns / NS_PER_S:.3f} s: '
                f'holding zero torque ({watchdog.trips} command timeouts)')

    def report(self, summary: RunSummary, lockstep: Lockstep) -> dict[str, Any]:
        """``summary`` plus the step, lockstep, command-timeout and refused-command
        counters, as the node logs it and msm_graph writes it."""
        return {**summary.as_dict(), 'steps': self.steps, 'missed_replies': lockstep.missed,
                'stale_replies': lockstep.stale, 'command_timeouts': self.command_timeouts,
                'rejected_frames': self.rejected_frames,
                'malformed_wrenches': self.malformed,
                'rejected_commands': {fault.value: n
                                      for fault, n in self.command_faults.items()}}

    def held_torque(self) -> Vector3:
        """realtime: the torque of the latest command at the current state (the dipole in
        the current true field for ``magnetorquer``, else the latest torque)."""
        if self.field is None:
            return self.torque
        torque, _, _ = dipole_command_torque(self.body_frame, self.body_frame, self.dipole,
                                     self.true_field)
        return self.torque if torque is None else torque

    def step(self, torque: tuple[float, float, float]) -> None:
        """Advance one sample period with the commanded body torque τ (N·m) held."""
        self.torque = torque
        period = self.period_ns / NS_PER_S
        applied: Sequence[float] | np.ndarray = torque
        if not self._ideal_actuator:
            applied = self.actuator.apply(np.array(torque), self.plant.angular_velocity, period)
        if self.disturbances.active:  # the plant's own: the controller does not know them
            applied = np.asarray(applied, dtype=float) + body_disturbance(
                self.disturbances, self.environment, self.plant.inertia, self.sim_ns / NS_PER_S,
                self.plant.quaternion, self._disturbance_rng)
        self.plant.advance(applied, period)
        self.sim_ns += self.period_ns
        self.steps += 1

    def summary(self, gain: float | None = None) -> RunSummary:
        return summarize(self.plant, gain, time=self.sim_ns / NS_PER_S)
