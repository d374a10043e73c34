# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The controller's whole per-sample logic (pure, no rclpy): IMU sample in, wrench decision out.

:class:`ControllerCore` is what ``msm_controller`` (and the replay of a recording) does
with each IMU sample (stamp in ns, ``frame_id``, ω in rad/s in the sensor frame)::

    guard → (rest-bias estimation: τ = 0) → ω_body = R (ω_sensor − bias) → low-pass
          → τ_servo (eq. tau.servo.L) → slew → |τ| limit → energy-conserving hold

or, with ``actuation: magnetorquer``, the dipole of :mod:`msm_ros.controller.field`.
Rejections, re-sends and new streams: docs/real-imu.md#bad-input-never-makes-a-torque.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from msm_ros.controller.diagnostics import ControllerState, InputWindow, assess
from msm_ros.controller.field import FieldFault, FieldStep
from msm_ros.controller.input_guard import Rejection, SampleGuard
from msm_ros.controller.parameters import controller_casimir
from msm_ros.errors import IntegrationError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.core import Level, NodeCore, Watchdog, WatchdogState
from msm_ros.servo.limits import limit_norm, limit_slew
from msm_ros.servo.sensor import LowPass, Mounting, RestBiasEstimator
from msm_ros.typing import Vector3
from msm_ros.units import NS_PER_S

__all__ = ['Action', 'Reply', 'ControllerCore']

_ZERO: Vector3 = (0.0, 0.0, 0.0)


class Action(str, enum.Enum):
    """What the node does with a sample (or a watchdog poll)."""

    PUBLISH = 'publish'  # a new torque for this sample
    RESEND = 'resend'    # the last answer again (an exact re-send of its sample)
    REJECT = 'reject'    # nothing
    ZERO = 'zero'        # the watchdog tripped: zero torque, stamped as the last sample


#: looked up once (an enum member read from its class costs ~0.2 µs on Python 3.11)
_PUBLISH, _ACTIVE = Action.PUBLISH, WatchdogState.ACTIVE


class Reply(NamedTuple):
    """The decision on one sample.

    The torque to publish (N·m, body frame) unless :attr:`Action.REJECT`, the rejection cause, a
    line for the node's log (or None), and with ``actuation: magnetorquer`` the dipole to publish
    (A·m², body frame; its torque m × B_measured is ``torque``).
    """

    action: Action
    torque: Vector3 | None = None
    cause: Rejection | None = None
    log: str | None = None
    dipole: Vector3 | None = None
    stamp_ns: int | None = None  # Action.ZERO: the last answered sample's stamp


class ControllerCore(NodeCore):
    """Everything ``msm_controller`` does per sample; build it with :meth:`from_parameters`.

    Attributes (read by the node and by tests): ``guard``, ``watchdog``, ``inertia`` (σ in
    the body frame), ``law``, ``bias`` (sensor frame, rad/s), ``bias_estimator`` (None
    unless estimating), ``omega``/``torque`` (the latest body ω and torque), ``window``.
    """

    inertia: InertiaTensor
    law: MetriplecticLaw

    def __init__(self, values: Mapping[str, Any], *, now: float = 0.0) -> None:
        super().__init__()
        self.mounting: Mounting = values['sensor_to_body']
        self.guard = SampleGuard(values['imu_frame_id'], values['max_angular_rate'])
        self.watchdog = Watchdog(values['imu_timeout'])
        self.lowpass = LowPass()
        self.window = InputWindow()
        self.bias = np.zeros(3)
        self.bias_estimator: RestBiasEstimator | None = None
        self.omega: Sequence[float] | None = None
        self.torque: Vector3 | None = None
        self._answered: tuple[int, float, float, float] | None = None
        self._answer: Vector3 = _ZERO
        self._answer_dipole: Vector3 | None = None
        self.magnetorquer: FieldStep | None = None
        self._window_start = now
        self._rejected_reported = 0
        self._stale_reported = 0
        self.hold_failures = 0  # samples whose hold prediction failed (published unprojected)
        self._values: Mapping[str, Any] = {}
        self.streams = 0  # imu streams started (the first one included)
        self.configure(values, set(values))

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], *, now: float = 0.0) -> ControllerCore:
        """Build the core of parsed controller parameters.

        ``values``: :func:`~msm_ros.servo.spec.parse_parameters` of ``controller_specs()``.
        """
        return cls(values, now=now)

    def warm(self) -> None:
        """Load the compiled kernels of the sample path now, not at the first sample.

        One sample through a scratch core of the same parameters, its answer dropped: a cold
        first call costs about 0.2 s (docs/performance.md, Compiled kernels), which a
        lockstep simulator would take for a late reply and a realtime loop as a lost period.
        """
        scratch = type(self)(self._values)
        scratch.on_sample(1, self._values['imu_frame_id'], (1e-3, 2e-3, 3e-3), now=0.0,
                          received_ns=0)

    # -- configuration ------------------------------------------------------------------
    def configure(self, values: Mapping[str, Any], changed: set[str]) -> None:
        """Apply the parsed ``values``, of which ``changed`` were just set (at start-up: all).

        A set ``estimate_bias_at_rest`` starts a new estimate, a changed cutoff
        resets the filter; the next sample sees the new values.

        Raises:
            ConfigError: a Casimir the torque cannot use
                (:func:`~msm_ros.controller.parameters.controller_casimir`).
        """
        self._values = values
        if changed & {'inertia', 'inertia_frame'}:
            self.inertia = self.mounting.inertia_in_body(values['inertia'],
                                                         values['inertia_frame'])
        self.law = MetriplecticLaw(self.inertia, values['gain'],
                                   casimir=controller_casimir(values))
        if 'gyro_bias' in changed:
            self.bias = np.array(values['gyro_bias'])
        if 'estimate_bias_at_rest' in changed and values['estimate_bias_at_rest']:
            self.bias_estimator = RestBiasEstimator(values['rest_bias_samples'])
        if 'lowpass_cutoff_hz' in changed:
            self.lowpass.cutoff = values['lowpass_cutoff_hz']
            self.lowpass.reset()
        self.guard.max_angular_rate = values['max_angular_rate']
        self.watchdog.timeout = values['imu_timeout']
        self._slew, self._limit = values['slew_rate_limit'], values['torque_limit']
        self._hold = values['energy_conserving_hold']
        self._hold_period, self._hold_step = values['hold_period'], values['hold_step']
        self._configure_magnetorquer(values)
        self._plan()

    def _configure_magnetorquer(self, values: Mapping[str, Any]) -> None:
        if values['actuation'] != 'magnetorquer':
            return
        limit = values['dipole_limit'] if math.isfinite(values['dipole_limit']) else 0.0
        if self.magnetorquer is None:
            self.magnetorquer = FieldStep(
                self.law, dipole_limit=limit, frame_id=values['imu_frame_id'],
                mounting=self.mounting, timeout=values['imu_timeout'],
                bdot_gain=values['bdot_gain'])
        else:
            self.magnetorquer.configure(self.law, dipole_limit=limit,
                                        timeout=values['imu_timeout'],
                                        bdot_gain=values['bdot_gain'])

    def _plan(self) -> None:
        """Decide which optional stages run per sample.

        With all of them off (the default) ω and τ stay 3 Python floats, with no numpy call
        per sample.
        """
        self.corrects_omega = (not self.mounting.identity or bool(np.any(self.bias))
                               or self.lowpass.cutoff > 0.0)
        self.shapes_torque = bool(self._slew or self._limit or self._hold)

    # -- per sample -----------------------------------------------------------------------
    def on_sample(self, stamp_ns: int, frame_id: str, omega: Sequence[float], *,
                  now: float, received_ns: int | None = None) -> Reply:
        """Decide on one IMU sample (ω in rad/s, sensor frame) received at ``now`` (s)."""
        x, y, z = omega
        restarted = None
        if self.watchdog.state is not _ACTIVE:  # a new stream after silence
            restarted = self._new_stream(stamp_ns, now)
        cause = self.guard.check(stamp_ns, frame_id, x, y, z)
        if cause is not None:
            return self._reject(cause, (stamp_ns, x, y, z), frame_id, now)
        self.streams += restarted is not None
        previous = self._answered
        self._answered = (stamp_ns, x, y, z)
        self.watchdog.feed(now)
        dt = (stamp_ns - previous[0]) / NS_PER_S if previous is not None else 0.0
        saturated, log, dipole = False, None, None
        torque: Vector3
        if self.bias_estimator is not None:
            log = self._estimate_bias(self.bias_estimator, np.array((x, y, z)))
            torque = _ZERO
            dipole = None if self.magnetorquer is None else _ZERO
        elif self.magnetorquer is not None:  # the workless part for τ = m × B
            omega = self._body_rate(x, y, z, dt) if self.corrects_omega else (x, y, z)
            period = self._hold_period or dt  # 0: from the stamps
            hold = (period, self._hold_step or period) if self._hold and period > 0 else None
            try:
                dipole, torque, _ = self.magnetorquer.command(omega, now=now, hold=hold)
            except IntegrationError as err:  # no prediction: the dipole of the sample's ω
                log = self._hold_failed(err, now)
                dipole, torque, _ = self.magnetorquer.command(omega, now=now)
            saturated = self.magnetorquer.limited
            self.omega = omega
        else:
            omega = self._body_rate(x, y, z, dt) if self.corrects_omega else (x, y, z)
            torque = self.law.torque_floats(omega)
            if self.shapes_torque:  # slew, |τ| limit and hold projection work on numpy
                last = None if self.torque is None else np.array(self.torque)
                shaped = limit_slew(np.array(torque), last, self._slew, dt)
                shaped, saturated = limit_norm(shaped, self._limit)
                period = self._hold_period or dt  # 0: from the stamps
                if self._hold and period > 0.0:  # last: a projection never raises |τ|
                    try:
                        shaped = energy_conserving_torque(
                            self.inertia.angular_momentum(omega), shaped, self.inertia,
                            period, self._hold_step or period)
                    except IntegrationError as err:  # no prediction: τ as limited so far
                        log = self._hold_failed(err, now)
                u, v, w = shaped.tolist()
                torque = u, v, w
            self.omega = omega
        self.torque = self._answer = torque
        self._answer_dipole = dipole
        latency = math.nan if received_ns is None else (received_ns - stamp_ns) / NS_PER_S
        self.window.add(latency, saturated)
        if restarted and self.streams > 1:
            log = restarted if log is None else f'{restarted}; {log}'
        return Reply(_PUBLISH, torque, None, log, dipole)

    def _new_stream(self, stamp_ns: int, now: float) -> str:
        """Forget the stream that fell silent (the watchdog is not active).

        Stamps, low-pass, torque hold and last answer are forgotten, and re-estimate the bias if
        ``estimate_bias_at_rest`` is set; returns the line to log once the stream's first
        sample is accepted.
        """
        self.guard.restart()
        self.lowpass.reset()
        self._answered = None
        self.torque = self.omega = None
        reset = 'stamps, low-pass and torque hold reset'
        values = self._values
        if values['estimate_bias_at_rest']:
            self.bias = np.array(values['gyro_bias'])
            self.bias_estimator = RestBiasEstimator(values['rest_bias_samples'])
            self._plan()
            reset += '; estimating the gyro bias at rest again'
        silence = self.watchdog.silence(now)
        return (f'new imu stream from stamp {stamp_ns} ns after '
                f'{"no" if silence is None else f"{silence:.3f} s of"} silence: {reset}')

    def _hold_failed(self, err: IntegrationError, now: float) -> str | None:
        """Count a hold prediction that failed; a log line at most every LOG_PERIOD s."""
        self.hold_failures += 1
        if not self.log.due('hold', now):
            return None
        return (f'energy-conserving hold skipped ({err}): torque published without the '
                f'projection; {self.hold_failures} so far')

    def on_field(self, stamp_ns: int, frame_id: str, field: Sequence[float], *,
                 now: float) -> str | None:
        """Take one magnetometer sample (``imu/mag``: T, sensor frame) received at ``now`` (s).

        Returns a log line for a refused one (throttled per cause), else None. Ignored
        unless ``actuation`` is magnetorquer.
        """
        if self.magnetorquer is None:
            return None
        fault = self.magnetorquer.on_field(stamp_ns, frame_id, field, now=now)
        if fault is None or not self.log.due(fault, now):
            return None
        return (f'imu/mag rejected ({fault.value}): stamp {stamp_ns} ns, frame_id '
                f'{frame_id!r} (expected {self.magnetorquer.frame_id or "any"!r}), B = '
                f'{list(field)} T; {self.magnetorquer.counts[fault]} so far')

    def on_malformed(self, reason: str, *, now: float) -> Reply:
        """Take bytes that are no IMU sample, received at ``now`` (s).

        ``reason`` is what the decoder found. No torque, counted as :attr:`Rejection.MALFORMED`,
        logged per cause.
        """
        cause = Rejection.MALFORMED
        self.guard.counts[cause] += 1
        log = None
        if self.log.due(cause, now):
            log = f'imu rejected (malformed): {reason}; {self.guard.counts[cause]} so far'
        return Reply(Action.REJECT, None, cause, log)

    def _body_rate(self, x: float, y: float, z: float, dt: float) -> Sequence[float]:
        """ω in the body frame, rad/s: R(ω_sensor − bias), low-passed (``corrects_omega``)."""
        corrected: list[float] = self.lowpass(
            self.mounting.to_body(np.array((x, y, z)) - self.bias), dt).tolist()
        return corrected

    def _reject(self, cause: Rejection, sample: tuple[int, float, float, float],
                frame_id: str, now: float) -> Reply:
        if cause is Rejection.DUPLICATE_STAMP and sample == self._answered:
            # the same answer, not a new torque; the sensor is alive: no silence
            self.watchdog.feed(now)
            return Reply(Action.RESEND, self._answer, dipole=self._answer_dipole)
        log = None
        if self.log.due(cause, now):
            log = (f'imu rejected ({cause.value}): stamp {sample[0]} ns, frame_id '
                   f'{frame_id!r} (expected {self.guard.frame_id or "any"!r}), '
                   f'ω = {list(sample[1:])} rad/s; {self.guard.counts[cause]} so far')
        return Reply(Action.REJECT, None, cause, log)

    def _estimate_bias(self, estimator: RestBiasEstimator, raw: np.ndarray) -> str | None:
        estimate = estimator.add(raw)
        if estimate is None:
            return None
        self.bias = estimate
        self.bias_estimator = None
        self._plan()
        return f'gyro bias estimated at rest: {estimate.tolist()} rad/s (sensor frame)'

    def poll(self, now: float) -> Reply | None:
        """The watchdog at ``now`` (s): :attr:`Action.ZERO` once per silence, else None."""
        if not self.watchdog.poll(now):
            return None
        self.torque = _ZERO
        log = f'no imu for {self.watchdog.timeout} s: zero torque published'
        # B-dot forgets the stream now, not at the next one's first imu sample: the field
        # samples that come before it belong to the new stream
        if self.magnetorquer is not None and self.magnetorquer.restart():
            log += '; B-dot field derivative reset'
        # the last sample's stamp, not the node clock: a bag stays in one time base
        stamp = None if self._answered is None else self._answered[0]
        return Reply(Action.ZERO, _ZERO, None, f'{log}; waiting for fresh data',
                     None if self.magnetorquer is None else _ZERO, stamp)

    # -- diagnostics ----------------------------------------------------------------------
    def diagnostics(self, now: float, *, qos_incompatible: int = 0
                    ) -> tuple[Level, str, list[tuple[str, str]]]:
        """One ``/diagnostics`` report of the window since the last one (which it closes)."""
        rejected = sum(self.guard.counts.values())
        state = ControllerState(
            window=self.window, window_seconds=max(now - self._window_start, 1e-9),
            watchdog=self.watchdog.state, silence=self.watchdog.silence(now),
            imu_timeout=self.watchdog.timeout, rejected=dict(self.guard.counts),
            rejected_in_window=rejected - self._rejected_reported,
            qos_incompatible=qos_incompatible, inertia=self.inertia,
            gain=self._values['gain'], omega=_array(self.omega), torque=_array(self.torque),
            bias=self.bias, estimating_bias=self.bias_estimator is not None,
            casimir=self.law.casimir)
        self.window = InputWindow()
        self._window_start = now
        self._rejected_reported = rejected
        level, message, values = assess(state)
        values.append(('imu streams', str(self.streams)))

        values.append(('hold prediction failures', str(self.hold_failures)))
        if self.magnetorquer is not None:
            values += self.magnetorquer.diagnostics()
            stale = self.magnetorquer.counts[FieldFault.STALE]
            if stale > self._stale_reported:
                level = max(level, Level.ERROR)
                problem = (f'{stale - self._stale_reported} samples without a fresh imu/mag '
                           '(> imu_timeout): zero dipole')
                message = problem if message == 'ok' else f'{message}; {problem}'
            self._stale_reported = stale
        return level, message, values


def _array(vector: Sequence[float] | None) -> np.ndarray | None:
    return None if vector is None else np.array(vector)
