"""Node ``simulator``: the free rigid body under the torque it receives on ``wrench``.

Publishes ``imu`` (sensor_msgs/Imu: body angular velocity, rad/s, and the integrated
attitude of frame ``body_frame_id`` in the inertial frame) and ``/clock`` (the sim time).

``lockstep``: each control period it publishes ``imu`` stamped with the sim time and steps
only when the ``wrench`` carrying that stamp arrives (or, after ``lockstep_timeout`` s of
wall time, with zero torque, counted and logged). Until the first reply it re-sends the
first sample, so start-up order and DDS discovery do not matter.
``realtime``: a wall-clock timer at ``control_period / real_time_factor`` steps with the
latest torque held.

Sensor and actuator options (all off by default; pure models in :mod:`msm_ros.servo.sensor` and
:mod:`msm_ros.servo.actuator`): the gyro can report ω with white noise, bias and quantization in
a sensor frame rotated by ``sensor_to_body`` (published as ``imu_frame_id``, with the
sensor frame's attitude), and the applied torque can saturate, lag and suffer viscous
friction. These work in both modes. ``imu_rate``, ``dropout_probability`` and ``latency``
need ``realtime``: lockstep pairs every sample with its wrench, so a lost or late sample
would only stall it for ``lockstep_timeout``. In realtime mode with ``imu_rate`` the timer
runs at ``imu_rate · real_time_factor`` and each tick advances 1/``imu_rate`` s of sim time
with the latest torque held; latency is rounded to whole IMU periods.
"""

from __future__ import annotations

import copy
import json
import math
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu

from msm_ros.servo.actuator import ActuatorModel
from msm_ros.physics.canonical import CanonicalPlant
from msm_ros.errors import ConfigError
from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import set_stamp, stamp_to_ns, to_vector3
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.servo.lockstep import Lockstep, Poll
from msm_ros.servo.parameters import simulator_specs
from msm_ros.servo.sensor import DelayLine, GyroModel
from msm_ros.physics.summary import RunSummary, summarize
from msm_ros.units import NS_PER_S

__all__ = ['SimulatorNode', 'main', 'RELIABLE']

#: QoS of the lockstep topics: reliable, keep last 10, volatile.
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _seconds_to_ns(seconds: float) -> int:
    return int(round(seconds * NS_PER_S))


class SimulatorNode(Node):
    """The simulated body; :attr:`finished` completes when ``duration`` is reached.

    ``log_summary=False`` leaves the end-of-run summary to the caller (msm_graph prints one).
    """

    def __init__(self, *, log_summary: bool = True, **kwargs) -> None:
        super().__init__('simulator', **kwargs)
        self._log_summary = log_summary
        self.params = ParameterSet(self, simulator_specs(), on_change=self._on_parameters)
        p = self.params
        plant = CanonicalPlant if p['model'] == 'canonical' else RigidBodyPlant
        self.plant = plant(p['inertia'], np.array(p['initial_angular_momentum']), p['dt'])
        self._lockstep = p['mode'] == 'lockstep'
        realtime_only = [name for name in ('imu_rate', 'dropout_probability', 'latency')
                         if p[name]]
        if self._lockstep and realtime_only:
            raise ConfigError(f'{", ".join(realtime_only)} need mode realtime (lockstep pairs '
                              'every sample with its wrench)')
        sample_period = 1.0 / p['imu_rate'] if p['imu_rate'] else p['control_period']
        self.period_ns = _seconds_to_ns(sample_period)
        self.end_ns = _seconds_to_ns(p['duration'])
        self.frame_id = p['body_frame_id']
        self.gyro = GyroModel(p['sensor_to_body'], p['gyro_noise_std'], np.array(p['gyro_bias']),
                              p['gyro_quantization'], p['dropout_probability'],
                              np.random.default_rng(p['seed']))
        self.actuator = ActuatorModel(p['actuator_torque_limit'], p['actuator_time_constant'],
                                      p['viscous_friction'])
        self._ideal_actuator = self.actuator.ideal
        self._delay: DelayLine[Imu] = DelayLine(round(p['latency'] / sample_period))
        self.dropped = 0
        self.sim_ns = 0
        self.torque = (0.0, 0.0, 0.0)
        self.rejected_frames = 0
        self.steps = 0
        self.finished = Future()
        self.lockstep = Lockstep(p['lockstep_timeout'], now=time.monotonic())

        self._exact_gyro = self.gyro.exact  # the options are read-only: decided once
        self._clock_msg = ClockMsg()  # both messages are reused, restamped in place per sample
        self._imu = Imu()
        self._imu.header.frame_id = p['imu_frame_id'] or self.frame_id
        # REP-145 / Imu.msg: no linear acceleration is produced (element 0 = -1); orientation
        # is exact (covariance zero), angular velocity has the gyro noise variance.
        self._imu.linear_acceleration_covariance[0] = -1.0
        for i in (0, 4, 8):
            self._imu.angular_velocity_covariance[i] = p['gyro_noise_std'] ** 2
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, RELIABLE)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._lockstep:
            self.pacing_timer = self.create_timer(self.lockstep.poll_period,
                                                  self._check_lockstep, clock=steady)
        else:
            self.pacing_timer = self.create_timer(self._tick_period(), self._tick, clock=steady)
        self._publish_state()

    def _tick_period(self) -> float:
        return self.period_ns / NS_PER_S / self.params['real_time_factor']

    @property
    def missed_replies(self) -> int:
        return self.lockstep.missed

    @property
    def stale_replies(self) -> int:
        return self.lockstep.stale

    def _on_parameters(self, changed: set[str]) -> None:
        self.lockstep.timeout = self.params['lockstep_timeout']
        period = self.lockstep.poll_period if self._lockstep else self._tick_period()
        self.pacing_timer.timer_period_ns = _seconds_to_ns(period)

    # -- publishing -------------------------------------------------------------------
    def _publish_state(self) -> None:
        set_stamp(self._clock_msg.clock, self.sim_ns)
        self._publish_clock()
        self._publish_imu()
        self.lockstep.sent(self.sim_ns, time.monotonic())

    def _publish_clock(self) -> None:
        # /clock is volatile: DDS hands a sample only to readers matched now, so with none
        # (no node on use_sim_time, no logger) publishing is pure cost: 10–20 µs of CPU per
        # step in the running loop, against < 1 µs for the count
        if self.clock_pub.get_subscription_count():
            self.clock_pub.publish(self._clock_msg)

    def _resend(self) -> None:
        """Handshake: the very same first sample (same noise draw), so a controller that
        already answered it recognises the re-send (lockstep has no delay or dropout)."""
        self._publish_clock()
        self.imu_pub.publish(self._imu)
        self.lockstep.resent(time.monotonic())

    def _publish_imu(self) -> None:
        """One gyro sample of the current state, as the configured sensor reports it."""
        gyro, plant = self.gyro, self.plant
        if self._exact_gyro:  # ω = σ⁻¹L on floats: no numpy per sample
            omega = plant.inertia.angular_velocity_floats(plant.momentum.tolist())
        else:
            omega = gyro.measure(plant.angular_velocity)
            if omega is None:
                self.dropped += 1
                return
        msg = self._imu if self._delay.length == 0 else copy.deepcopy(self._imu)
        set_stamp(msg.header.stamp, self.sim_ns)
        if gyro.mounting.identity:  # the plant's own quaternion: no Rotation per sample
            x, y, z, w = plant.quaternion
        else:
            x, y, z, w = (plant.attitude * gyro.mounting.rotation).as_quat().tolist()
        q = msg.orientation
        q.x, q.y, q.z, q.w = x, y, z, w
        to_vector3(omega, msg.angular_velocity)
        msg = self._delay.push(msg)
        if msg is not None:
            self.imu_pub.publish(msg)

    def _step(self, torque: tuple[float, float, float]) -> None:
        """Advance one sample period with the body torque τ (N·m) held, then publish."""
        self.torque = torque
        period = self.period_ns / NS_PER_S
        if not self._ideal_actuator:
            torque = self.actuator.apply(np.array(torque), self.plant.angular_velocity, period)
        self.plant.advance(torque, period)
        self.sim_ns += self.period_ns
        self.steps += 1
        self._publish_state()
        if self.end_ns and self.sim_ns >= self.end_ns:
            self._finish()

    def _finish(self) -> None:
        self.lockstep.stop()
        for timer in list(self.timers):
            timer.cancel()
        summary = self.summary()
        if self._log_summary:
            self.get_logger().info(f'reached duration {self.sim_ns / NS_PER_S:.3f} s\n'
                                   f'{summary.format()}')
            self.get_logger().info('summary: ' + json.dumps(self.report(summary)))
        if not self.finished.done():
            self.finished.set_result(summary)

    def summary(self, gain: float | None = None) -> RunSummary:
        return summarize(self.plant, gain, time=self.sim_ns / NS_PER_S)

    def report(self, summary: RunSummary) -> dict:
        """``summary`` plus the lockstep counters, as logged and written by msm_graph."""
        return {**summary.as_dict(), 'steps': self.steps, 'missed_replies': self.missed_replies,
                'stale_replies': self.stale_replies, 'rejected_frames': self.rejected_frames}

    # -- callbacks --------------------------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped) -> None:
        if msg.header.frame_id != self.frame_id:
            self.rejected_frames += 1
            self.get_logger().warn(
                f'wrench rejected: frame_id {msg.header.frame_id!r} is not the body frame '
                f'{self.frame_id!r} (torque must be given in body axes)',
                throttle_duration_sec=5.0)
            return
        t = msg.wrench.torque
        torque = t.x, t.y, t.z
        if not (math.isfinite(torque[0]) and math.isfinite(torque[1])
                and math.isfinite(torque[2])):
            self.get_logger().warn('wrench rejected: non-finite torque',
                                   throttle_duration_sec=5.0)
            return
        if not self._lockstep:
            self.torque = torque
        elif self.lockstep.reply(stamp_to_ns(msg.header.stamp)):
            self._step(torque)

    def _check_lockstep(self) -> None:
        poll = self.lockstep.poll(time.monotonic())
        if poll is Poll.RESEND_AND_LOG:
            self.get_logger().info('waiting for a controller to answer on wrench')
        if poll in (Poll.RESEND, Poll.RESEND_AND_LOG):
            self._resend()
        elif poll is Poll.TIMEOUT:
            self.get_logger().warn(
                f'no wrench for t = {self.sim_ns / NS_PER_S:.3f} s within '
                f'{self.lockstep.timeout} s; stepping with zero torque '
                f'({self.missed_replies} missed)', throttle_duration_sec=5.0)
            self._step((0.0, 0.0, 0.0))

    def _tick(self) -> None:
        self._step(self.torque)


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    node = SimulatorNode()
    runtime.run(node, node.finished)


if __name__ == '__main__':
    main()
