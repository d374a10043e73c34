# SPDX-License-Identifier: Apache-2.0
"""The allocator node's per-sample logic (pure, no rclpy): body torque in, actuator commands out.

:class:`AllocatorCore` is what ``msm_allocator`` does with each ``wrench`` (torque in N·m,
body frame): check it, allocate it to the N actuators of ``joints`` with
:class:`~msm_ros.servo.allocation.Allocator` (minimum norm, one common saturation factor,
so τ·ω = 0 of eq. tau.servo.L survives), and keep the figures of ``/diagnostics``. A
wrench in another frame or malformed is ignored; a non-finite one, or no available
actuator, commands zero; every command is finite and within its bound. What it refuses
and counts: docs/actuation.md#through-ros.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from msm_ros.allocator.wheels import WheelFault, WheelStage
from msm_ros.errors import ConfigError
from msm_ros.servo.allocation import Allocation, Allocator, actuator_config
from msm_ros.servo.core import Level, NodeCore
from msm_ros.servo.wheels import WheelAllocation

__all__ = ['Fault', 'AllocatorReply', 'AllocatorCore',
           'STRUCTURE']

#: The parameters that fix the actuator set (read-only on the node).
STRUCTURE = frozenset({'joints', 'actuator_axes', 'actuator_limits'})


class Fault(str, enum.Enum):
    """Why a wrench got no allocation of its own (each counted)."""

    WRONG_FRAME = 'wrong_frame'      # ignored: not the body frame
    NON_FINITE = 'non_finite'        # zero commands
    NO_ACTUATOR = 'no_actuator'      # zero commands: every actuator unavailable
    MALFORMED = 'malformed'          # ignored: bytes that are no WrenchStamped


class AllocatorReply(NamedTuple):
    """The decision on one wrench.

    The commands to publish (None: publish nothing), the allocation behind them (None when
    ignored), the fault if any, a log line (or None) and, for a wrench that waited for its
    wheel state, its stamp (ns; None: the wrench at hand).
    """

    commands: tuple[float, ...] | None
    allocation: Allocation | WheelAllocation | None = None
    fault: Fault | WheelFault | None = None
    log: str | None = None
    stamp: int | None = None


class AllocatorCore(NodeCore):
    """Everything ``msm_allocator`` does per wrench.

    ``values`` are the parsed parameters (:func:`~msm_ros.allocator.parameters.allocator_specs`).

    Attributes: ``config``, ``allocator``, ``counts`` (faults so far), ``last`` (the latest
    fault-free :class:`Allocation`), and the figures of the current diagnostics window
    (fault-free wrenches only).
    """

    def __init__(self, values: Mapping[str, Any], *, now: float = 0.0) -> None:
        super().__init__()
        self.config = actuator_config(values)
        self.allocator = Allocator(self.config.actuators)
        self.wheels = (WheelStage(values, self.config)
                       if values['actuator_type'] == 'wheels' else None)
        self.counts: dict[Fault | WheelFault, int] = {
            **dict.fromkeys(Fault, 0), **dict.fromkeys(WheelFault if self.wheels else (), 0)}
        self.last: Allocation | None = None
        self._reported = 0
        self._window_start = now
        self._samples = self._saturated = 0
        self._min_scale = 1.0
        self._peak_unallocated = 0.0
        self._peak_utilisation: NDArray[np.float64] = np.zeros(self.config.actuators.count)
        self._limiting: str | None = None  # the wheel that last limited the factor
        self._open_window(now)

    @property
    def joints(self) -> tuple[str, ...]:
        """The actuator (joint) names, in command order."""
        return self.config.joints

    def check(self, values: Mapping[str, Any]) -> str | None:
        """Return why the parsed ``values`` cannot be applied (None: they can).

        The reason a run-time set of ``available`` is refused.
        """
        try:
            actuator_config(values)
        except ConfigError as err:
            return str(err)
        return None

    def configure(self, values: Mapping[str, Any]) -> None:
        """Apply checked ``values`` (:meth:`check`).

        A new ``available`` mask is used from the next wrench on; the solvers of masks seen before
        are kept.
        """
        config = actuator_config(values)
        old = self.config.actuators
        rebuilt = not (np.array_equal(config.actuators.axes, old.axes)
                       and np.array_equal(config.actuators.limits, old.limits))
        self.config = config
        if rebuilt:
            self.allocator = Allocator(config.actuators)
            self._peak_utilisation = np.zeros(config.actuators.count)

    # -- per sample -----------------------------------------------------------------------
    def on_wrench(self, frame_id: str, torque: Sequence[float], *, now: float,
                  stamp: int = 0) -> AllocatorReply:
        """Allocate one wrench (torque in N·m, body frame).

        ``stamp``: its stamp, ns; ``now``: when it was received, s.
        """
        expected = self.config.frame_id
        if expected and frame_id != expected:
            return AllocatorReply(None, None, Fault.WRONG_FRAME, self._log(
                Fault.WRONG_FRAME, now, f'wrench ignored: frame_id {frame_id!r} is not the '
                f'body frame {expected!r}'))
        if self.wheels is not None:
            return self._wheel_wrench(stamp, tuple(torque), now)
        allocation = self.allocator.allocate(torque, self.config.available)
        fault = None
        if not all(map(math.isfinite, torque)):
            fault = Fault.NON_FINITE
        elif allocation.rank == 0:
            fault = Fault.NO_ACTUATOR
        if fault is None:
            self._record(allocation)
        commands = tuple(allocation.commands.tolist())
        log = None if fault is None else self._log(
            fault, now, f'zero commands: {allocation.reason}')
        return AllocatorReply(commands, allocation, fault, log)

    # -- wheels ---------------------------------------------------------------------------
    def _wheel_wrench(self, stamp: int, torque: tuple[float, ...], now: float
                      ) -> AllocatorReply:
        """Wheel commands of one wrench, or none yet if its wheel state is still to come."""
        assert self.wheels is not None
        zero = (0.0,) * len(self.joints)
        if not all(map(math.isfinite, torque)):
            return AllocatorReply(zero, None, Fault.NON_FINITE, self._log(
                Fault.NON_FINITE, now, f'zero commands: non-finite torque {list(torque)}'))
        fault = self.wheels.fault(now)
        if fault is not None:
            return AllocatorReply(zero, None, fault, self._log(
                fault, now, f'zero commands: {fault.value} '
                f'({self.wheels.refused or "no fresh joint_states and imu"})'))
        if not self.wheels.ready(stamp):
            self.wheels.waiting = (stamp, torque)
            return AllocatorReply(None)
        return self._wheel_reply(torque, None)

    def _wheel_reply(self, torque: Sequence[float], stamp: int | None) -> AllocatorReply:
        assert self.wheels is not None
        allocation = self.wheels.allocate(torque)
        self._samples += 1
        self._saturated += allocation.saturated
        self._min_scale = min(self._min_scale, allocation.scale)
        if allocation.limiting is not None:
            self._limiting = self.joints[allocation.limiting]
        self._peak_utilisation = np.maximum(
            self._peak_utilisation, np.abs(allocation.commands) / self.config.actuators.limits)
        return AllocatorReply(tuple(allocation.commands.tolist()), allocation, stamp=stamp)

    def on_wheel_state(self, stamp: int, names: Sequence[str], speeds: Sequence[float], *,
                       now: float) -> AllocatorReply | None:
        """Take one joint_states sample (velocity = Ω, rad/s).

        Returns the commands of a wrench that waited for it, or a refusal to log.
        """
        assert self.wheels is not None
        return self._state_taken(self.wheels.on_joint_states(stamp, names, speeds, now),
                                 WheelFault.BAD_STATE, now)

    def on_imu(self, stamp: int, omega: Sequence[float], *, now: float
               ) -> AllocatorReply | None:
        """Take one imu sample (ω, rad/s, sensor frame), as :meth:`on_wheel_state`."""
        assert self.wheels is not None
        return self._state_taken(self.wheels.on_imu(stamp, omega, now), WheelFault.BAD_IMU,
                                 now)

    def _state_taken(self, refused: str | None, fault: WheelFault, now: float
                     ) -> AllocatorReply | None:
        assert self.wheels is not None
        waiting = self.wheels.waiting
        if refused is not None:  # a wrench waiting for this state gets zero
            self.wheels.waiting = None
            zero = None if waiting is None else (0.0,) * len(self.joints)
            return AllocatorReply(zero, None, fault, self._log(fault, now, refused),
                                  None if waiting is None else waiting[0])
        if waiting is None or not self.wheels.ready(waiting[0]):
            return None
        self.wheels.waiting = None
        return self._wheel_reply(waiting[1], waiting[0])

    def malformed(self, reason: str, *, now: float) -> AllocatorReply:
        """Bytes that are no WrenchStamped (``reason``): ignored, counted."""
        return AllocatorReply(None, None, Fault.MALFORMED, self._log(
            Fault.MALFORMED, now, f'wrench ignored (malformed): {reason}'))

    def _log(self, fault: Fault | WheelFault, now: float, text: str) -> str | None:
        self.counts[fault] += 1
        if not self.log.due(fault, now):
            return None
        return f'{text}; {self.counts[fault]} so far'

    def _record(self, allocation: Allocation) -> None:
        self.last = allocation
        self._samples += 1
        self._saturated += allocation.saturated
        self._min_scale = min(self._min_scale, allocation.saturation)
        self._peak_unallocated = max(self._peak_unallocated,
                                     float(np.linalg.norm(allocation.unallocated)))
        self._peak_utilisation = np.maximum(self._peak_utilisation, allocation.utilisation)

    def _open_window(self, now: float) -> None:
        self._window_start = now
        self._samples = self._saturated = 0
        self._min_scale = 1.0
        self._peak_unallocated = 0.0
        self._peak_utilisation = np.zeros(self.config.actuators.count)
        self._limiting = None

    def _wheel_values(self) -> list[tuple[str, str]]:
        """The wheel speeds (rad/s) of the latest joint_states, with actuator_type wheels."""
        if self.wheels is None:
            return []
        speeds = self.wheels.speeds
        shown = ['n/a'] * len(self.joints) if speeds is None else [
            f'{value:.6g}' for value in speeds.values.tolist()]
        return [(f'wheel speed {name} [rad/s]', text)
                for name, text in zip(self.joints, shown, strict=True)]

    # -- diagnostics ----------------------------------------------------------------------
    def diagnostics(self, now: float) -> tuple[Level, str, list[tuple[str, str]]]:
        """Close the window since the last report and return its ``/diagnostics`` report.

        Level, reason and key/value pairs: input rate, saturation factor (smallest in
        the window), unallocated torque (largest |·| in the window and the latest vector,
        N·m, body frame), per-actuator utilisation |u_i|/ℓ_i (largest in the window),
        unavailable actuators, rank of the available axes and the fault counts.
        """
        joints, last = self.config.joints, self.last
        unavailable = [name for name, up in zip(joints, self.config.available, strict=True)
                       if not up]
        rank = self.allocator.solver(self.config.available).rank
        faults = sum(self.counts.values())
        problems: list[tuple[Level, str]] = []
        if rank < 3:
            what = 'part of the torque cannot' if rank else 'no torque can'
            problem = f'available axes span rank {rank} < 3: {what} be delivered'
            problems.append((Level.ERROR, problem))
        if unavailable:
            problems.append((Level.WARN, f'unavailable: {", ".join(unavailable)}'))
        if self._saturated:
            which = '' if self._limiting is None else f', limited by {self._limiting}'
            problems.append((Level.WARN, (f'saturated in {self._saturated} of '
                                          f'{self._samples} samples (factor down to '
                                          f'{self._min_scale:.6g}{which})')))
        if faults > self._reported:
            causes = ', '.join(f'{f.value} {n}' for f, n in self.counts.items() if n)
            problems.append((Level.WARN, (f'{faults - self._reported} wrenches faulty '
                                          f'(total: {causes})')))
        level = max((lvl for lvl, _ in problems), default=Level.OK)
        seconds = max(now - self._window_start, 1e-9)
        values = [
            ('input rate [Hz]', f'{self._samples / seconds:.6g}'),
            ('saturation factor', f'{self._min_scale:.6g}'),
            ('unallocated torque max [N m]', f'{self._peak_unallocated:.6g}'),
            ('unallocated torque [N m]', 'n/a' if last is None
             else ' '.join(f'{v:.6g}' for v in last.unallocated)),
            ('rank', str(rank)),
            ('unavailable', ', '.join(unavailable) or 'none'),
            *((f'utilisation {name}', f'{u:.6g}')
              for name, u in zip(joints, self._peak_utilisation.tolist(), strict=True)),
            *((f'rejected {fault.value}', str(n)) for fault, n in self.counts.items()),
            *self._wheel_values(),
        ]
        self._reported = faults
        self._open_window(now)
        return level, '; '.join(text for _, text in problems) or 'ok', values
