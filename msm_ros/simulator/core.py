# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's body (pure, no rclpy): plant, gyro model, actuator and IMU delay.

:class:`SimulatorCore` is what the ``simulator`` node advances: the free rigid body
(eq. MPdotL, or the canonical model of eq022) under a command held for one sample period,
driven through ``actuation`` (:mod:`msm_ros.simulator.actuators`; ``wheels``: the gyrostat of
:mod:`msm_ros.simulator.wheels`) and seen through the gyro model and the transport delay;
the orbit, field model and disturbance torques are the plant's (:mod:`msm_ros.simulator.space`).
Stamps are sim time in ns; ω is rad/s in the sensor frame, the attitude that of the sensor
frame in the inertial frame. The options are off by default; :data:`REALTIME_ONLY` ones need
mode realtime. In realtime the held command drops to zero after ``wrench_timeout`` s of
steady-clock silence (docs/faults-and-security.md).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from msm_ros.errors import ConfigError
from msm_ros.law.canonical import CanonicalPlant
from msm_ros.physics.gyrostat import GyrostatPlant
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.servo.core import Level, NodeCore, Watchdog, WatchdogState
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
from msm_ros.simulator.wheels import (
    WheelState,
    wheel_joints,
    wheel_plant,
    wheel_report,
    wheel_state,
)
from msm_ros.typing import Vector3
from msm_ros.units import NS_PER_S

__all__ = ['ImuSample', 'SimulatorCore', 'REALTIME_ONLY', 'Command']

#: A held command: the body torque τ (3 values, N·m) or N wheel motor torques (N·m).
Command = tuple[float, ...]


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
        self.actuation: str = values['actuation']
        self.wheels = wheel_joints(values) if self.actuation == 'wheels' else None
        if self.wheels is not None and values['model'] != 'reduced':
            raise ConfigError('actuation wheels needs model reduced (the gyrostat)')
        plant = CanonicalPlant if values['model'] == 'canonical' else RigidBodyPlant
        self.plant = plant(values['inertia'], np.array(values['initial_angular_momentum']),
                           values['dt']) if self.wheels is None else wheel_plant(values)
        #: the command that drives nothing: zero torque, or zero on every wheel
        self.zero_command: Command = (0.0,) * (3 if self.wheels is None
                                               else len(self.wheels.joints))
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
        self._period = self.period_ns / NS_PER_S  # s: the period each step holds a command
        delay = round(values['latency'] / period)  # in whole sample periods
        self._delay: DelayLine[ImuSample] | None = DelayLine(delay) if delay else None  # 0: none
        self.sim_ns = 0
        self.steps = 0
        self.dropped = 0
        self.torque: Command = self.zero_command
        self.body_frame: str = values['body_frame_id']
        self.motors = (MotorModel.from_parameters(values) if self.actuation == 'motors'
                       else None)
        #: the orbit and its field (inertial frame), for the magnetorquer and the disturbances
        self.environment = environment_from_parameters(values)
        self.disturbances = disturbances_from_parameters(values)
        #: the command goes to the plant as given: wheel torques, or an ideal actuator and
        #: no disturbance torque (the default)
        self._as_given = isinstance(self.plant, GyrostatPlant) or (
            self._ideal_actuator and not self.disturbances.active)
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
        takers: dict[str, Callable[[str, Sequence[Any]], tuple[Command | None, str]]] = {
            'motors': lambda _, values: self.joint_torque(*values),
            'wheels': lambda _, values: self.wheel_command(*values),
            'magnetorquer': self.take_dipole}
        self.take_command = takers.get(self.actuation, self.take_wrench)

    @property
    def done(self) -> bool:
        """True once ``duration`` (if any) is reached."""
        return bool(self.end_ns) and self.sim_ns >= self.end_ns

    def measure(self) -> ImuSample | None:
        """The gyro sample of the current state to publish now.

        None when it is lost (dropout) or still in the delay line.
        """
        plant = self.plant
        omega: Sequence[float]
        quaternion: Sequence[float]
        if self._exact_gyro:  # ω = σ⁻¹L on floats, the plant's own quaternion: no numpy
            omega, quaternion = plant.gyro_floats()
        else:
            gyro = self.gyro
            measured = gyro.measure(plant.angular_velocity)
            if measured is None:
                self.dropped += 1
                return None
            omega = measured.tolist()
            if gyro.mounting.identity:  # the plant's own quaternion: no Rotation per sample
                quaternion = plant.quaternion
            else:
                quaternion = (plant.attitude * gyro.mounting.rotation).as_quat().tolist()
        sample = ImuSample(self.sim_ns, omega, quaternion)
        return sample if self._delay is None else self._delay.push(sample)

    def measure_field(self) -> Vector3 | None:
        """The magnetometer sample to publish now (T, sensor frame), or None.

        With ``actuation: magnetorquer`` B_true of the current state is kept for the dipole
        torque (:class:`~msm_ros.simulator.actuators.FieldModel`); else None.
        """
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

    def diagnostics(self, now: float) -> tuple[Level, str, list[tuple[str, str]]]:
        """ERROR once the orbit has stopped (a propagator error mid-run), else OK.

        The node folds in the pacing's and command authority's status; ``now`` is unused (the
        plant's status has no window).
        """
        del now
        stopped = self.orbit_stopped
        if stopped is None:
            return Level.OK, 'ok', []
        return Level.ERROR, f'orbit stopped: {stopped}', [('orbit', 'stopped')]

    def joint_torque(self, names: Sequence[str], efforts: Sequence[float]
                     ) -> tuple[Vector3 | None, str]:
        """The body torque of one joint_commands sample through the motor model.

        (None, reason) for a refused one (counted in :attr:`command_faults`).
        """
        if self.motors is None:
            raise ConfigError(f'joint_commands need actuation motors, not {self.actuation}')
        torque, fault, reason = self.motors.torque(names, efforts)
        if fault is not None:
            self.command_faults[fault] += 1
        return torque, reason

    def wheel_command(self, names: Sequence[str], efforts: Sequence[float]
                      ) -> tuple[Command | None, str]:
        """The motor torques (N·m, ``joints`` order) of one joint_commands sample.

        (None, reason) for a refused one (counted in :attr:`command_faults`).
        """
        assert self.wheels is not None
        u, fault, reason = self.wheels.efforts(names, efforts)
        if u is None:
            assert fault is not None
            self.command_faults[fault] += 1
            return None, reason
        return tuple(u.tolist()), ''

    def measure_wheels(self) -> WheelState | None:
        """The joint_states sample of the current state with ``actuation: wheels``, else None.

        Per wheel: angle, Ω relative to the body, applied motor torque.
        """
        if self.wheels is None or not isinstance(self.plant, GyrostatPlant):
            return None
        return wheel_state(self.plant, self.wheels.joints)

    def take_dipole(self, frame_id: str, dipole: Sequence[float]) -> tuple[Vector3 | None, str]:
        """Take the dipole m (A·m², body frame) and return its torque m × B_true (N·m).

        B_true at the current state; (None, reason) for a refused one (counted in
        :attr:`command_faults`).
        """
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
        """The body torque τ (N·m) of one ``wrench`` sample.

        (None, reason) for one not in the body frame (counted in :attr:`rejected_frames`) or a
        non-finite one (counted in :attr:`command_faults` as non_finite).
        """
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
        """Take bytes that are no command message: (None, reason), counted.

        ``reason`` is what the decoder found; counted in :attr:`malformed`.
        """
        self.malformed += 1
        return None, f'malformed: {reason}'

    @property
    def command_timeouts(self) -> int:
        """realtime: silences in which the held torque dropped to zero (wrench_timeout)."""
        return self.command_watchdog.trips

    def hold_command(self, torque: Command, *, now: float) -> str | None:
        """Realtime: hold the body torque τ (N·m) of a command taken at ``now``.

        ``now`` is s on a steady clock; held until the next one or :meth:`poll`. Returns a line for
        the log when it ends a silence in which the held torque had dropped to zero, else None.
        """
        resumed = self.command_watchdog.state is WatchdogState.TIMED_OUT
        self.torque = torque
        self.command_watchdog.feed(now)
        if not resumed:
            return None
        return f'command resumed at t = {self.sim_ns / NS_PER_S:.3f} s'

    def poll(self, now: float) -> str | None:
        """Realtime, before each step: drop a command held past ``wrench_timeout``.

        Once no command has been held for ``wrench_timeout`` s (> 0) at ``now`` (s, steady
        clock), drop the held torque (and dipole) to zero,
        count it and return a line for the log; once per silence, else None.
        """
        watchdog = self.command_watchdog
        if not watchdog.timeout or not watchdog.poll(now):
            return None
        self.torque, self.dipole = self.zero_command, (0.0, 0.0, 0.0)
        return (f'no command for {watchdog.timeout} s at t = {self.sim_ns / NS_PER_S:.3f} s: '
                f'holding zero torque ({watchdog.trips} command timeouts)')

    def report(self, summary: RunSummary, lockstep: Lockstep) -> dict[str, Any]:
        """The run's summary with the node's counters.

        ``summary`` plus the step, lockstep, command-timeout and refused-command counters (and
        the wheels' figures), as the node logs it and msm_graph writes it.
        """
        wheels = {'wheels': wheel_report(self.plant)} if isinstance(self.plant,
                                                                    GyrostatPlant) else {}
        return {**summary.as_dict(), **wheels, 'steps': self.steps,
                'missed_replies': lockstep.missed,
                'stale_replies': lockstep.stale, 'command_timeouts': self.command_timeouts,
                'rejected_frames': self.rejected_frames,
                'malformed_wrenches': self.malformed,
                'rejected_commands': {fault.value: n
                                      for fault, n in self.command_faults.items()}}

    def held_torque(self) -> Command:
        """Realtime: the torque of the latest command at the current state.

        The dipole in the current true field for ``magnetorquer``, else the latest torque.
        """
        if self.field is None:
            return self.torque
        torque, _, _ = dipole_command_torque(self.body_frame, self.body_frame, self.dipole,
                                     self.true_field)
        return self.torque if torque is None else torque

    def warm(self) -> None:
        """Load the plant's compiled kernels now, not at the first step: a scratch copy steps.

        A cold first call costs about 0.2 s (docs/performance.md, Compiled kernels): a lost
        period in realtime, a late sample in lockstep.
        """
        copy.deepcopy(self.plant).advance(self.zero_command, self.period_ns / NS_PER_S)

    def step(self, torque: Command) -> None:
        """Advance one sample period with the command held.

        The command is the body torque τ (N·m), or the wheels' motor torques.
        """
        self.torque = torque
        self.plant.advance(torque if self._as_given else self._applied(torque), self._period)
        self.sim_ns += self.period_ns
        self.steps += 1

    def _applied(self, torque: Command) -> Sequence[float] | np.ndarray:
        """The body torque the plant feels: τ through the actuator, plus the disturbances."""
        applied: Sequence[float] | np.ndarray = torque
        if not self._ideal_actuator:
            applied = self.actuator.apply(np.array(torque), self.plant.angular_velocity,
                                          self._period)
        if self.disturbances.active:  # the plant's own: the controller does not know them
            applied = np.asarray(applied, dtype=float) + body_disturbance(
                self.disturbances, self.environment, self.plant.inertia, self.sim_ns / NS_PER_S,
                self.plant.quaternion, self._disturbance_rng)
        return applied

    def summary(self, gain: float | None = None) -> RunSummary:
        """The run's summary at the current sim time (``summarize``)."""
        return summarize(self.plant, gain, time=self.sim_ns / NS_PER_S)
