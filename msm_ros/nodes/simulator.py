"""Node ``simulator``: the free rigid body under the torque it receives on ``wrench``.

Publishes ``imu`` (sensor_msgs/Imu: ω, rad/s, and attitude of the sensor frame) and
``/clock`` (sim time). ``lockstep`` steps when the ``wrench`` carrying the stamp of the
sample arrives (:mod:`msm_ros.servo.lockstep`), ``realtime`` on a wall-clock timer with the
latest torque held. Body, gyro and actuator: :class:`msm_ros.servo.simulation.SimulatedBody`.
``actuation`` (:mod:`msm_ros.servo.plant_actuation`) picks the command topic instead of
``wrench``: ``motors`` takes ``joint_commands`` (sensor_msgs/JointState, ``effort`` per
joint, through the simulator's own motor model), ``magnetorquer`` takes
``magnetorquer/dipole`` (geometry_msgs/Vector3Stamped, A·m², body frame) and applies
τ = m × B_true; it publishes the magnetometer sample on ``imu/mag``
(sensor_msgs/MagneticField, T, sensor frame) just before each ``imu`` with the same stamp.
Lockstep pairs either by stamp, as it pairs wrenches.
``imu`` and ``/clock`` go out as serialized bytes, ``wrench`` is taken raw
(:mod:`msm_ros.nodes.wire`); bytes that are no WrenchStamped count as :attr:`malformed`.
"""

from __future__ import annotations

import json
import math
import time

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState, MagneticField

from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import imu_encoder, set_stamp, stamp_to_ns
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.nodes.wire import WireError, WrenchDecoder, encode_clock
from msm_ros.physics.summary import RunSummary
from msm_ros.servo.lockstep import Lockstep, Poll
from msm_ros.servo.parameters import simulator_specs
from msm_ros.servo.simulation import SimulatedBody
from msm_ros.units import NS_PER_S

__all__ = ['SimulatorNode', 'main', 'RELIABLE']

#: QoS of the lockstep topics: reliable, keep last 10, volatile.
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class SimulatorNode(Node):
    """Thin shell around :class:`SimulatedBody` (:attr:`body`) and the :class:`Lockstep`
    protocol; :attr:`finished` completes when ``duration`` is reached.

    ``log_summary=False`` leaves the end-of-run summary to the caller (msm_graph prints one).
    """

    def __init__(self, *, log_summary: bool = True, **kwargs) -> None:
        super().__init__('simulator', **kwargs)
        self._log_summary = log_summary
        self.params = p = ParameterSet(self, simulator_specs(), on_change=self._on_parameters)
        self._lockstep = p['mode'] == 'lockstep'
        self.body = SimulatedBody(p.values, lockstep=self._lockstep)
        self.plant = self.body.plant
        self.frame_id = p['body_frame_id']
        self.rejected_frames = self.malformed = 0
        self.finished = Future()
        self.lockstep = Lockstep(p['lockstep_timeout'], now=time.monotonic())
        self._imu = imu_encoder(p['imu_frame_id'] or self.frame_id, p['gyro_noise_std'] ** 2)
        self._decode = WrenchDecoder().decode
        self._sample = b''  # the latest Imu, serialized
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self._subscribe_commands(p['actuation'])
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        pace = self._check_lockstep if self._lockstep else lambda: self._step(
            self.body.held_torque())
        self.pacing_timer = self.create_timer(self._pacing_period(), pace, clock=steady)
        self._publish_state()

    def _subscribe_commands(self, actuation: str) -> None:
        """What drives the body (``actuation``): ``wrench``; ``joint_commands`` (motors);
        ``magnetorquer/dipole``, with the field sample published on ``imu/mag``."""
        self.mag_pub = None
        if actuation == 'motors':
            self.create_subscription(JointState, 'joint_commands', self._on_joint_commands,
                                     RELIABLE)
        elif actuation == 'magnetorquer':
            self.create_subscription(Vector3Stamped, 'magnetorquer/dipole', self._on_dipole,
                                     RELIABLE)
            self.mag_pub = self.create_publisher(MagneticField, 'imu/mag', RELIABLE)
            self._mag = MagneticField()
            self._mag.header.frame_id = self.params['imu_frame_id'] or self.frame_id
            variance = self.params['mag_noise_std'] ** 2
            self._mag.magnetic_field_covariance = [variance, 0.0, 0.0, 0.0, variance, 0.0,
                                                   0.0, 0.0, variance]
        else:
            self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, RELIABLE,
                                     raw=True)

    steps = property(lambda self: self.body.steps)
    missed_replies = property(lambda self: self.lockstep.missed)

    def _pacing_period(self) -> float:
        if self._lockstep:
            return self.lockstep.poll_period
        return self.body.period_ns / NS_PER_S / self.params['real_time_factor']

    def _on_parameters(self, changed: set[str]) -> None:
        self.lockstep.timeout = self.params['lockstep_timeout']
        self.pacing_timer.timer_period_ns = int(round(self._pacing_period() * NS_PER_S))

    def _publish_state(self) -> None:
        """/clock and the gyro sample of the current state; its reply is awaited now."""
        self._publish_clock()
        field = self.body.measure_field()  # before imu: the controller pairs it with the next
        if field is not None:
            set_stamp(self._mag.header.stamp, self.body.sim_ns)
            m = self._mag.magnetic_field
            m.x, m.y, m.z = field
            self.mag_pub.publish(self._mag)
        sample = self.body.measure()
        if sample is not None:
            self._sample = self._imu.encode(sample.stamp_ns, sample.quaternion, sample.omega)
            self.imu_pub.publish(self._sample)
        self.lockstep.sent(self.body.sim_ns, time.monotonic())

    def _publish_clock(self) -> None:
        # volatile: with no reader matched now publishing is pure cost (10–20 µs per step)
        if self.clock_pub.get_subscription_count():
            self.clock_pub.publish(encode_clock(self.body.sim_ns))

    def _step(self, torque: tuple[float, float, float]) -> None:
        """Advance one sample period with the body torque τ (N·m) held, then publish."""
        self.body.step(torque)
        self._publish_state()
        if self.body.done:
            self._finish()

    def _finish(self) -> None:
        self.lockstep.stop()
        for timer in list(self.timers):
            timer.cancel()
        summary = self.summary()
        if self._log_summary:
            self.get_logger().info(f'reached duration {self.body.sim_ns / NS_PER_S:.3f} s\n'
                                   f'{summary.format()}')
            self.get_logger().info('summary: ' + json.dumps(self.report(summary)))
        if not self.finished.done():
            self.finished.set_result(summary)

    def summary(self, gain: float | None = None) -> RunSummary:
        return self.body.summary(gain)

    def report(self, summary: RunSummary) -> dict:
        """``summary`` plus the lockstep counters, as logged and written by msm_graph."""
        return {**summary.as_dict(), 'steps': self.steps, 'missed_replies': self.missed_replies,
                'stale_replies': self.lockstep.stale, 'rejected_frames': self.rejected_frames,
                'malformed_wrenches': self.malformed,
                'rejected_commands': {fault.value: n
                                      for fault, n in self.body.command_faults.items()}}

    def _on_command(self, stamp_ns: int, torque: tuple[float, float, float] | None,
                    reason: str) -> None:
        """A joint_commands or dipole sample turned into its torque (None: refused)."""
        if torque is None:
            self.get_logger().warn(f'command rejected: {reason}', throttle_duration_sec=5.0)
        elif not self._lockstep:
            self.body.torque = torque
        elif self.lockstep.reply(stamp_ns):
            self._step(torque)

    def _on_joint_commands(self, msg: JointState) -> None:
        torque, reason = self.body.joint_torque(msg.name, msg.effort)
        self._on_command(stamp_to_ns(msg.header.stamp), torque, reason)

    def _on_dipole(self, msg: Vector3Stamped) -> None:
        m = msg.vector
        torque, reason = self.body.take_dipole(msg.header.frame_id, (m.x, m.y, m.z))
        self._on_command(stamp_to_ns(msg.header.stamp), torque, reason)

    def _on_wrench(self, raw: bytes) -> None:
        try:
            stamp, frame_id, tx, ty, tz = self._decode(raw)
        except WireError as err:
            self.malformed += 1
            self.get_logger().warn(f'wrench rejected (malformed): {err}',
                                   throttle_duration_sec=5.0)
            return
        torque = tx, ty, tz
        if frame_id != self.frame_id:
            self.rejected_frames += 1
            self.get_logger().warn(
                f'wrench rejected: frame_id {frame_id!r} is not the body frame '
                f'{self.frame_id!r} (torque must be given in body axes)',
                throttle_duration_sec=5.0)
        elif not all(map(math.isfinite, torque)):
            self.get_logger().warn('wrench rejected: non-finite torque',
                                   throttle_duration_sec=5.0)
        elif not self._lockstep:
            self.body.torque = torque
        elif self.lockstep.reply(stamp):
            self._step(torque)

    def _check_lockstep(self) -> None:
        poll = self.lockstep.poll(time.monotonic())
        if poll is Poll.RESEND_AND_LOG:
            self.get_logger().info('waiting for a controller to answer on wrench')
        if poll in (Poll.RESEND, Poll.RESEND_AND_LOG):
            self._publish_clock()  # the very same first sample: the controller knows it
            if self.mag_pub is not None:
                self.mag_pub.publish(self._mag)
            self.imu_pub.publish(self._sample)
            self.lockstep.resent(time.monotonic())
        elif poll is Poll.TIMEOUT:
            self.get_logger().warn(
                f'no wrench for t = {self.body.sim_ns / NS_PER_S:.3f} s within '
                f'{self.lockstep.timeout} s; stepping with zero torque '
                f'({self.missed_replies} missed)', throttle_duration_sec=5.0)
            self._step((0.0, 0.0, 0.0))


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    node = SimulatorNode()
    runtime.run(node, node.finished)


if __name__ == '__main__':
    main()
