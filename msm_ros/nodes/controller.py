"""Node ``msm_controller``: the metriplectic servo-motor on a ROS graph, ready for a real IMU.

Subscribes ``imu`` (sensor_msgs/Imu; only ``angular_velocity`` is used, rad/s, in the
sensor frame ``imu_frame_id``) and publishes ``wrench`` (geometry_msgs/WrenchStamped:
torque in N·m in the body frame ``body_frame_id``, force zero) with the IMU sample's
stamp, so a lockstep simulator can pair them. Per accepted sample (pure pieces in
:mod:`msm_ros.servo.input_guard`, :mod:`msm_ros.servo.sensor`, :mod:`msm_ros.servo.actuator`):

    ω_body = R (ω_sensor − bias) → low-pass → τ_servo (eq. tau.servo.L) → slew → |τ| limit

Stages that are off (the default: identity mounting, zero bias, no filter, no limits) are
skipped, and then the sample stays 3 Python floats from Imu to wrench (the torque law by
:func:`~msm_ros.physics.metriplectic.metriplectic_torque_floats`): ≈ 40–60 µs less CPU per sample
than the numpy pipeline in the running node (benchmarks/latency.py, docs/performance.md).

A rejected sample (:class:`~msm_ros.servo.input_guard.Rejection`) publishes nothing, except an
exact re-send of the last answered sample (same stamp, same ω), which gets the same wrench
again: a lockstep simulator re-sends its first sample until it hears an answer. A silent
IMU trips the watchdog: one zero torque, then nothing until data returns. ``/diagnostics``
(diagnostic_msgs/DiagnosticArray) reports the state every ``diagnostics_period`` s.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

from msm_ros.servo.actuator import limit_norm, limit_slew
from msm_ros.servo.diagnostics import ControllerState, InputWindow, assess
from msm_ros.servo.input_guard import Rejection, SampleGuard, Watchdog, WatchdogState
from msm_ros.physics.metriplectic import MetriplecticLaw
from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import to_vector3
from msm_ros.nodes.parameters import (ParameterSet, Spec, finite, non_negative, one_of,
                                      positive, vector3)
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.physics.sampled_data import energy_conserving_torque
from msm_ros.servo.sensor import LowPass, Mounting, RestBiasEstimator
from msm_ros.units import NS_PER_S

__all__ = ['ControllerNode', 'main']

_LOG_PERIOD = 5.0  # s between two log lines about the same rejection cause


def _limit(value: float) -> float:
    """A limit: ≥ 0, NaN rejected; 0 or inf switches it off."""
    value = float(value)
    if math.isnan(value) or value < 0.0:
        raise ValueError(f'must be >= 0 (0 or inf = off), got {value}')
    return value


def _depth(value: int) -> int:
    if not 1 <= int(value) <= 1000:
        raise ValueError(f'must be in [1, 1000], got {value}')
    return int(value)


def _count(value: int) -> int:
    if int(value) < 1:
        raise ValueError(f'must be >= 1, got {value}')
    return int(value)


_RELIABILITY = one_of('best_effort', 'reliable')


def specs() -> list[Spec]:
    return [
        Spec('inertia', [10.0, 5.0, 1.0],
             'Inertia tensor σ, kg·m²: 3 principal moments or 9 entries (row-major, symmetric '
             'positive definite) in the frame inertia_frame', InertiaTensor.from_values),
        Spec('inertia_frame', 'body', 'Frame inertia is given in: body, or sensor (rotated '
             'to the body frame with sensor_to_body)', one_of('body', 'sensor'),
             read_only=True, constraints='body | sensor'),
        Spec('gain', 0.1, "The paper's 2kC'(L²), s: > 0 aligns L with the major principal "
             'axis, < 0 with the minor one', finite),
        Spec('energy_conserving_hold', False, 'Project τ so that, held for hold_period, it does '
             'no work on the predicted body (msm_ros.physics.sampled_data): no sampled-data H drift',
             bool),
        Spec('hold_period', 0.1, 'Hold interval the wrench is applied for, s (the simulator '
             'control_period)', positive, floating_point_range=(1e-6, 10.0)),
        Spec('hold_step', 0.1, 'Integration step of the hold prediction, s (the simulator dt '
             'for an exact match)', positive, floating_point_range=(1e-6, 10.0)),
        Spec('imu_frame_id', 'body', 'frame_id expected on imu (the sensor frame); empty '
             'accepts any', str, read_only=True),
        Spec('body_frame_id', 'body', 'frame_id of the published wrench', str, read_only=True),
        Spec('sensor_to_body', [0.0, 0.0, 0.0, 1.0], 'Rotation R of the IMU frame into the '
             'body frame, ω_body = R ω_sensor: quaternion x, y, z, w', Mounting.from_quaternion,
             read_only=True),
        Spec('gyro_bias', [0.0, 0.0, 0.0], 'Gyro bias subtracted from ω, rad/s, sensor frame',
             vector3),
        Spec('estimate_bias_at_rest', False, 'When set (at start-up or later) the body is '
             'known to be at rest: average rest_bias_samples samples into gyro bias, '
             'publishing zero torque meanwhile', bool),
        Spec('rest_bias_samples', 200, 'Samples averaged by estimate_bias_at_rest', _count),
        Spec('lowpass_cutoff_hz', 0.0, 'First-order low-pass cutoff on ω, Hz; 0 = off. Adds '
             'a delay ≈ 1/(2π f_c) s', non_negative, floating_point_range=(0.0, 1e4)),
        Spec('torque_limit', 0.0, '|τ| limit, N·m, applied by scaling the norm (τ·ω = 0 '
             'kept); 0 or inf = off', _limit),
        Spec('slew_rate_limit', 0.0, '|dτ/dt| limit, N·m/s; 0 or inf = off', _limit),
        Spec('imu_timeout', 0.5, 'Watchdog: no imu for this long (s) publishes zero torque '
             'once', positive, floating_point_range=(1e-3, 60.0)),
        Spec('max_angular_rate', 100.0, 'Largest plausible |ω| component, rad/s; larger '
             'samples are rejected', positive, floating_point_range=(1e-3, 1e4)),
        Spec('imu_qos_reliability', 'best_effort', 'imu subscription reliability '
             '(sensor-data QoS by default)', _RELIABILITY, read_only=True,
             constraints='best_effort | reliable'),
        Spec('imu_qos_depth', 5, 'imu subscription keep-last depth', _depth, read_only=True),
        Spec('wrench_qos_reliability', 'reliable', 'wrench publisher reliability',
             _RELIABILITY, read_only=True, constraints='best_effort | reliable'),
        Spec('wrench_qos_depth', 10, 'wrench publisher keep-last depth', _depth,
             read_only=True),
        Spec('diagnostics_period', 1.0, '/diagnostics period, s', positive, read_only=True,
             floating_point_range=(0.01, 60.0)),
    ]


def _array(vector: Sequence[float] | None) -> np.ndarray | None:
    return None if vector is None else np.array(vector)


def _qos(reliability: str, depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliability == 'reliable'
                      else ReliabilityPolicy.BEST_EFFORT)


class ControllerNode(Node):
    """Thin shell: Imu → guard → sensor model → τ_servo(ω) → limits → WrenchStamped."""

    def __init__(self, **kwargs) -> None:
        super().__init__('msm_controller', **kwargs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock = self.get_clock()  # ROS time (sim time under use_sim_time), for latency
        self._watchdog_timer = None
        self.params = ParameterSet(self, specs(), on_change=self._configure)
        p = self.params
        self.mounting: Mounting = p['sensor_to_body']
        self.guard = SampleGuard(p['imu_frame_id'], p['max_angular_rate'])
        self.watchdog = Watchdog(p['imu_timeout'])
        self.lowpass = LowPass()
        self.window = InputWindow()
        self.qos_incompatible = 0
        self.bias = np.zeros(3)
        self.bias_estimator: RestBiasEstimator | None = None
        self.omega: Sequence[float] | None = None  # the latest accepted sample, body frame
        self.torque: tuple[float, float, float] | None = None
        self._answered: tuple[int, float, float, float] | None = None
        self._last_log: dict[Rejection, float] = {}
        self._rejected_reported = 0
        self._configure(set(p.values))

        self._wrench = WrenchStamped()
        self._wrench.header.frame_id = p['body_frame_id']
        self._zero = WrenchStamped()
        self._zero.header.frame_id = p['body_frame_id']
        self.wrench_pub = self.create_publisher(
            WrenchStamped, 'wrench', _qos(p['wrench_qos_reliability'], p['wrench_qos_depth']),
            event_callbacks=PublisherEventCallbacks(incompatible_qos=self._on_incompatible))
        self.create_subscription(
            Imu, 'imu', self._on_imu, _qos(p['imu_qos_reliability'], p['imu_qos_depth']),
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible))
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._window_start = time.monotonic()
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics,
                          clock=self._steady)

    # -- configuration ------------------------------------------------------------------
    def _configure(self, changed: set[str]) -> None:
        """Apply changed parameters at once (called at start-up and on every accepted set)."""
        p = self.params
        if changed & {'inertia', 'inertia_frame'}:
            self.inertia = self.mounting.inertia_in_body(p['inertia'], p['inertia_frame'])
        if 'gyro_bias' in changed:
            self.bias = np.array(p['gyro_bias'])
        if 'estimate_bias_at_rest' in changed and p['estimate_bias_at_rest']:
            self.bias_estimator = RestBiasEstimator(p['rest_bias_samples'])
        if 'lowpass_cutoff_hz' in changed:
            self.lowpass.cutoff = p['lowpass_cutoff_hz']
            self.lowpass.reset()
        if 'max_angular_rate' in changed:
            self.guard.max_angular_rate = p['max_angular_rate']
        if 'imu_timeout' in changed:
            self.watchdog.timeout = p['imu_timeout']
            if self._watchdog_timer is not None:
                self.destroy_timer(self._watchdog_timer)
            # polled 4× per timeout: the zero torque follows the last sample within 1.25×
            self._watchdog_timer = self.create_timer(
                p['imu_timeout'] / 4.0, self._check_watchdog, clock=self._steady)
        self._plan()

    def _plan(self) -> None:
        """Decide which optional stages run per sample: with all of them off (the default)
        ω and τ stay 3 Python floats, with no numpy call per sample."""
        p = self.params
        self._correct_omega = (not self.mounting.identity or bool(np.any(self.bias))
                               or self.lowpass.cutoff > 0.0)
        self._shape_torque = bool(p['slew_rate_limit'] or p['torque_limit']
                                  or p['energy_conserving_hold'])

    # -- callbacks ------------------------------------------------------------------------
    def _on_imu(self, msg: Imu) -> None:
        stamp = msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec
        w = msg.angular_velocity
        x, y, z = w.x, w.y, w.z
        now = time.monotonic()
        if self.watchdog.state is not WatchdogState.ACTIVE:  # a new stream after silence
            self.guard.restart()
            self.lowpass.reset()
            self._answered = None
        cause = self.guard.check(stamp, msg.header.frame_id, x, y, z)
        if cause is not None:
            self._reject(cause, msg, now, (stamp, x, y, z))
            return
        previous = self._answered
        self._answered = (stamp, x, y, z)
        self.watchdog.feed(now)
        dt = (stamp - previous[0]) / NS_PER_S if previous is not None else 0.0
        out = self._wrench
        out.header.stamp = msg.header.stamp
        saturated = False
        if self.bias_estimator is not None:
            self._estimate_bias(np.array((x, y, z)))
            torque = (0.0, 0.0, 0.0)
        else:
            p = self.params.values
            omega = x, y, z
            if self._correct_omega:
                omega = self.lowpass(self.mounting.to_body(np.array(omega) - self.bias),
                                     dt).tolist()
            torque = MetriplecticLaw(self.inertia, p['gain']).torque_floats(omega)
            if self._shape_torque:  # slew, |τ| limit and hold projection work on numpy
                previous = None if self.torque is None else np.array(self.torque)
                shaped = limit_slew(np.array(torque), previous, p['slew_rate_limit'], dt)
                shaped, saturated = limit_norm(shaped, p['torque_limit'])
                if p['energy_conserving_hold']:  # last: a projection never raises |τ|
                    shaped = energy_conserving_torque(
                        self.inertia.angular_momentum(omega), shaped, self.inertia,
                        p['hold_period'], p['hold_step'])
                torque = tuple(shaped.tolist())
            self.omega = omega
        self.torque = torque
        to_vector3(torque, out.wrench.torque)
        self.wrench_pub.publish(out)
        self.window.add((self._receive_ns() - stamp) / NS_PER_S, saturated)

    def _receive_ns(self) -> int:
        """ROS time now, ns: the system clock unless simulated time is active (cheaper)."""
        clock = self._clock
        return clock.now().nanoseconds if clock.ros_time_is_active else time.time_ns()

    def _reject(self, cause: Rejection, msg: Imu, now: float,
                sample: tuple[int, float, float, float]) -> None:
        if cause is Rejection.DUPLICATE_STAMP and sample == self._answered:
            self.wrench_pub.publish(self._wrench)  # the same answer again, not a new torque
            return
        if now - self._last_log.get(cause, -math.inf) > _LOG_PERIOD:
            self._last_log[cause] = now
            self.get_logger().warn(
                f'imu rejected ({cause.value}): stamp {sample[0]} ns, frame_id '
                f'{msg.header.frame_id!r} (expected {self.guard.frame_id or "any"!r}), '
                f'ω = {list(sample[1:])} rad/s; {self.guard.counts[cause]} so far')

    def _estimate_bias(self, raw: np.ndarray) -> None:
        estimate = self.bias_estimator.add(raw)
        if estimate is not None:
            self.bias = estimate
            self.bias_estimator = None
            self._plan()
            self.get_logger().info(f'gyro bias estimated at rest: {estimate.tolist()} rad/s '
                                   '(sensor frame)')

    def _check_watchdog(self) -> None:
        if self.watchdog.poll(time.monotonic()):
            self._zero.header.stamp = self.get_clock().now().to_msg()
            self.wrench_pub.publish(self._zero)
            self.torque = (0.0, 0.0, 0.0)
            self.get_logger().warn(f'no imu for {self.watchdog.timeout} s: zero torque '
                                   'published; waiting for fresh data')

    def _on_incompatible(self, event) -> None:
        self.qos_incompatible += 1
        self.get_logger().error(
            f'incompatible QoS with a peer (policy {event.last_policy_kind}, '
            f'{event.total_count} in total): its messages are dropped')

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        rejected = sum(self.guard.counts.values())
        state = ControllerState(
            window=self.window, window_seconds=max(now - self._window_start, 1e-9),
            watchdog=self.watchdog.state, silence=self.watchdog.silence(now),
            imu_timeout=self.watchdog.timeout, rejected=dict(self.guard.counts),
            rejected_in_window=rejected - self._rejected_reported,
            qos_incompatible=self.qos_incompatible, inertia=self.inertia,
            gain=self.params['gain'], omega=_array(self.omega), torque=_array(self.torque),
            bias=self.bias,
            estimating_bias=self.bias_estimator is not None)
        level, message, values = assess(state)
        self.window = InputWindow()
        self._window_start = now
        self._rejected_reported = rejected
        status = DiagnosticStatus(
            level=bytes([int(level)]), name=f'{self.get_name()}: imu → wrench',
            message=message, hardware_id=self.guard.frame_id,
            values=[KeyValue(key=key, value=value) for key, value in values])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    runtime.run(ControllerNode())


if __name__ == '__main__':
    main()
