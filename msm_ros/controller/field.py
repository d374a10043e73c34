# SPDX-License-Identifier: Apache-2.0
"""The controller's magnetorquer stage (pure, no rclpy): field samples in, a dipole per IMU sample.

With ``actuation: magnetorquer`` the MSM torque (eq. tau.servo.L) is made workless for
τ = m × B with the latest ``imu/mag`` sample (tesla, sensor frame, rotated into the body
frame) by :class:`~msm_ros.servo.magnetorquer.MagnetorquerLaw`, or replaced by B-dot
detumbling with ``bdot_gain`` > 0. The dipole (A·m², body frame) goes on
``magnetorquer/dipole``, the torque it expects, m × B_measured, on ``wrench``. A field in
another frame, non-finite, stale (``imu_timeout``) or ∥ ω gives a zero dipole, counted.
Derivation and behaviour: docs/actuation.md#magnetorquers.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence

import numpy as np

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.servo.magnetorquer import BDot, DipoleCommand, MagnetorquerLaw
from msm_ros.servo.sensor import Mounting
from msm_ros.typing import Vector3
from msm_ros.units import NS_PER_S

__all__ = ['FieldFault', 'FieldStep']

_ZERO: Vector3 = (0.0, 0.0, 0.0)


class FieldFault(enum.Enum):
    """Why a field sample was refused, or why a dipole command is zero (each counted)."""

    NON_FINITE = 'field_non_finite'
    WRONG_FRAME = 'field_wrong_frame'
    STALE = 'field_stale'                 # no good field sample within imu_timeout
    PARALLEL = 'field_parallel_to_omega'  # B ∥ ω: no workless magnetic torque


class FieldStep:
    """The latest body-frame field and the dipole law.

    Args:
        law: the MSM law (σ in the body frame, gain).
        dipole_limit: A·m² on every body axis (0 = none), by one common factor.
        frame_id: the frame expected on imu/mag ('' accepts any).
        mounting: R, sensor → body.
        timeout: s after which the latest field sample is stale.
        bdot_gain: k > 0, A·m²·s/T: B-dot detumbling instead of the MSM (0 = the MSM).
    """

    def __init__(self, law: MetriplecticLaw, *, dipole_limit: float, frame_id: str,
                 mounting: Mounting, timeout: float, bdot_gain: float = 0.0) -> None:
        self.frame_id = frame_id
        self.mounting = mounting
        self.counts: dict[FieldFault, int] = dict.fromkeys(FieldFault, 0)
        self.field: Vector3 | None = None  # body frame, T
        self.field_stamp_ns: int | None = None
        self.dipole: Vector3 = _ZERO
        self.limited = False  # the latest dipole was scaled down by dipole_limit
        self._received = -math.inf
        self.bdot: BDot | None = None
        self._bdot_command: DipoleCommand | None = None
        self.configure(law, dipole_limit=dipole_limit, timeout=timeout, bdot_gain=bdot_gain)

    def configure(self, law: MetriplecticLaw, *, dipole_limit: float, timeout: float,
                  bdot_gain: float = 0.0) -> None:
        """Use ``law`` with ``dipole_limit`` (A·m²), field ``timeout`` (s) and ``bdot_gain``."""
        self.law = MagnetorquerLaw(law, dipole_limit)
        self.timeout = timeout
        gain = 0.0 if self.bdot is None else self.bdot.gain
        if bdot_gain != gain or (self.bdot is not None and
                                 self.bdot.dipole_limit != dipole_limit):
            self.bdot = BDot(bdot_gain, dipole_limit) if bdot_gain > 0.0 else None
            self._bdot_command = None

    def restart(self) -> bool:
        """Forget the B-dot field memory (a new IMU stream); True if B-dot is on."""
        self._bdot_command = None
        if self.bdot is None:
            return False
        self.bdot.previous = None
        return True

    def on_field(self, stamp_ns: int, frame_id: str, field: Sequence[float], *,
                 now: float) -> FieldFault | None:
        """Take one imu/mag sample (T, sensor frame) received at ``now`` (s)."""
        if self.frame_id and frame_id != self.frame_id:
            self.counts[FieldFault.WRONG_FRAME] += 1
            return FieldFault.WRONG_FRAME
        x, y, z = field
        if not math.isfinite(x + y + z):
            self.counts[FieldFault.NON_FINITE] += 1
            return FieldFault.NON_FINITE
        body = (x, y, z) if self.mounting.identity else tuple(
            self.mounting.to_body(np.array((x, y, z))).tolist())
        self.field = (body[0], body[1], body[2])
        self.field_stamp_ns = stamp_ns
        self._received = now
        if self.bdot is not None:
            self._bdot_command = self.bdot.command(self.field, stamp_ns / NS_PER_S)
        return None

    def command(self, omega: Sequence[float], *, now: float,
                hold: tuple[float, float] | None = None
                ) -> tuple[Vector3, Vector3, FieldFault | None]:
        """(m A·m², m × B_measured N·m, fault) for the body rate ω (rad/s) at ``now`` (s).

        ``hold`` = (period, step) s: the energy-conserving hold, m × B ⊥ W = ∫ω dt over the
        period (:meth:`~msm_ros.servo.magnetorquer.MagnetorquerLaw.held_command`).
        """
        if self.field is None or now - self._received > self.timeout:
            self.counts[FieldFault.STALE] += 1
            self.dipole, self.limited = _ZERO, False
            return _ZERO, _ZERO, FieldFault.STALE
        if self.bdot is not None:  # B-dot: the dipole of the latest field sample
            command = self._bdot_command or DipoleCommand(
                np.zeros(3), np.zeros(3), 1.0, 'no field derivative yet')
        elif hold is None:
            command = self.law.command(omega, self.field)
        else:
            command = self.law.held_command(omega, self.field, period=hold[0],
                                            max_step=hold[1])
        fault = None
        if command.reason is not None and (self.bdot is None  # B-dot: its overflow only
                                           or command.reason.startswith('non-finite')):
            fault = FieldFault.PARALLEL if 'parallel' in command.reason else FieldFault.NON_FINITE
            self.counts[fault] += 1
        m, t = command.dipole.tolist(), command.torque.tolist()
        self.dipole, self.limited = (m[0], m[1], m[2]), command.limited
        return self.dipole, (t[0], t[1], t[2]), fault

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/value pairs: the latest field and dipole (body frame) and the fault counts."""
        field = 'n/a' if self.field is None else ' '.join(f'{v:.6g}' for v in self.field)
        return [('field (body frame) [T]', field),
                ('dipole (body frame) [A m^2]', ' '.join(f'{v:.6g}' for v in self.dipole)),
                *((f'rejected {fault.value}', str(n)) for fault, n in self.counts.items())]
