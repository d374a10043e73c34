# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The allocator's wheel step (pure, no rclpy): ``actuator_type: wheels``.

The wheel torques need the state the MSM torque was computed at: ω (``imu``, sensor frame,
rad/s) and the wheel speeds Ω (``joint_states`` velocity, rad/s relative to the body). A
wrench newer than the latest state waits for it (a newer wrench replaces one still waiting).
A stale, missing or bad state gives zero commands with the cause counted, as the controller
does with a stale IMU. The law: :class:`~msm_ros.servo.wheels.WheelAllocator`; details:
docs/actuation.md (Reaction wheels).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from msm_ros.physics.gyrostat import WheelSet
from msm_ros.servo.allocation import ActuatorConfig
from msm_ros.servo.wheels import WheelAllocation, WheelAllocator
from msm_ros.typing import Array

__all__ = ['WheelFault', 'Sample', 'WheelStage']


class WheelFault(str, enum.Enum):
    """Why a wrench got zero wheel commands, or a state was refused (each counted)."""

    NO_STATE = 'no_wheel_state'         # no joint_states or imu yet
    STALE_STATE = 'stale_wheel_state'   # the latest is older than wheel_state_timeout
    BAD_STATE = 'bad_wheel_state'       # wrong length or names, non-finite speeds
    BAD_IMU = 'bad_imu'                 # non-finite ω


class Sample(NamedTuple):
    """A state input: its stamp (ns), its values and the steady time it came (s)."""

    stamp: int
    values: Array
    received: float


def _values(values: Mapping[str, Any], name: str, count: int) -> Array:
    array = np.array(values[name], dtype=float)
    return np.full(count, float(array[0])) if array.size == 1 else array


class WheelStage:
    """The wheel allocation of one node: the law, the latest ω and Ω, a waiting wrench."""

    def __init__(self, values: Mapping[str, Any], config: ActuatorConfig) -> None:
        count = config.actuators.count
        self.joints = config.joints
        self._index = {name: i for i, name in enumerate(self.joints)}
        self.allocator = WheelAllocator(
            WheelSet.from_values(config.actuators.axes, _values(values, 'wheel_inertia',
                                                                count)),
            np.array(config.actuators.limits), _values(values, 'wheel_speed_limit', count),
            _values(values, 'wheel_power_limit', count), values['control_period'],
            _values(values, 'wheel_speed_bias', count), values['wheel_bias_gain'],
            inertia=values['inertia'])
        self.mounting = values['sensor_to_body']
        self.timeout: float = values['wheel_state_timeout']
        self.speeds: Sample | None = None
        self.omega: Sample | None = None
        self.waiting: tuple[int, tuple[float, ...]] | None = None  # a wrench ahead of Ω
        self.refused: str | None = None  # why the latest joint_states was refused

    def on_joint_states(self, stamp: int, names: Sequence[str], speeds: Sequence[float],
                        now: float) -> str | None:
        """Take one joint_states sample; the reason it is refused, or None."""
        self.refused = self._check(names, speeds)
        if self.refused is not None:
            self.speeds = None
            return self.refused
        self.speeds = Sample(stamp, self._ordered(names, speeds), now)
        return None

    def _ordered(self, names: Sequence[str], speeds: Sequence[float]) -> Array:
        values = np.asarray(speeds, dtype=float)
        if names:
            values = values[np.argsort([self._index[name] for name in names])]
        return values

    def _check(self, names: Sequence[str], speeds: Sequence[float]) -> str | None:
        count = len(self.joints)
        if len(speeds) != count or (names and len(names) != count):
            return (f'joint_states needs {count} velocities for joints {list(self.joints)}, '
                    f'got {len(speeds)} and {len(names)} names')
        if names and sorted(self._index.get(name, -1) for name in names) != list(range(count)):
            return f'joint_states names {list(names)} are not the joints {list(self.joints)}'
        if not all(map(math.isfinite, speeds)):
            return f'non-finite wheel speeds {list(speeds)}'
        return None

    def on_imu(self, stamp: int, omega: Sequence[float], now: float) -> str | None:
        """Take one imu sample (ω in the sensor frame).

        Returns the reason it is refused, or None (a refused one leaves no ω: the next wrench
        gets zero).
        """
        if not all(map(math.isfinite, omega)):
            self.omega = None
            return f'non-finite imu angular velocity {list(omega)}'
        self.omega = Sample(stamp, self.mounting.to_body(np.asarray(omega, dtype=float)), now)
        return None

    def ready(self, stamp: int) -> bool:
        """Whether the state of the wrench stamped ``stamp`` (ns) is in."""
        return (self.speeds is not None and self.omega is not None
                and self.speeds.stamp >= stamp and self.omega.stamp >= stamp)

    def fault(self, now: float) -> WheelFault | None:
        """Why the latest state cannot be used at ``now`` (steady s), or None."""
        if self.refused is not None:
            return WheelFault.BAD_STATE
        if self.speeds is None or self.omega is None:
            return WheelFault.NO_STATE
        if self.timeout and now - min(self.speeds.received, self.omega.received) > self.timeout:
            return WheelFault.STALE_STATE
        return None

    def allocate(self, torque: Sequence[float]) -> WheelAllocation:
        """The wheel commands of τ (N·m, body frame) at the latest state (see :meth:`fault`)."""
        assert self.speeds is not None and self.omega is not None
        return self.allocator.allocate(torque, self.omega.values, self.speeds.values)
