# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node ``simulator``: the rigid body under the torque it is commanded, ``imu`` and ``/clock``.

The command is ``wrench`` (geometry_msgs/WrenchStamped), or by ``actuation``
``joint_commands`` (sensor_msgs/JointState) or ``magnetorquer/dipole``
(geometry_msgs/Vector3Stamped, with ``imu/mag``, sensor_msgs/MagneticField, published just
before each ``imu`` with its stamp). Body, sensors and what a command is worth:
:class:`msm_ros.simulator.core.SimulatorCore`; ``lockstep`` and ``realtime``:
:mod:`msm_ros.simulator.lockstep`; all topics as bytes: :mod:`msm_ros.nodes.wire`.
"""

from __future__ import annotations

import json
import time

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState, MagneticField

from msm_ros.nodes import runtime, wire
from msm_ros.nodes.authority import Authority
from msm_ros.nodes.conversions import imu_encoder, magnetic_field_encoder
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.servo.core import LOG_PERIOD, Level
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.lockstep import Lockstep, Poll
from msm_ros.simulator.parameters import simulator_specs
from msm_ros.simulator.summary import RunSummary
from msm_ros.units import NS_PER_S

__all__ = ['SimulatorNode', 'main', 'RELIABLE']

#: QoS of the lockstep topics: reliable, keep last 10, volatile.
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: The command topic, its type and decoder by ``actuation``.
COMMANDS = {'wrench': ('wrench', WrenchStamped, wire.WrenchDecoder),
            'motors': ('joint_commands', JointState, wire.JointStateDecoder),
            'magnetorquer': ('magnetorquer/dipole', Vector3Stamped, wire.Vector3StampedDecoder)}


class SimulatorNode(Node):
    """Thin shell around :class:`SimulatorCore` (:attr:`body`) and :class:`Lockstep`;
    :attr:`finished` completes at ``duration``. ``log_summary=False`` leaves the end-of-run
    summary to the caller (msm_graph prints one)."""

    def __init__(self, *, log_summary: bool = True, **kwargs) -> None:
        super().__init__('simulator', **kwargs)
        self._log_summary = log_summary
        self.params = p = ParameterSet(self, simulator_specs(), on_change=self._on_parameters)
        self._lockstep = p['mode'] == 'lockstep'
        self.body = body = SimulatorCore(p.values, lockstep=self._lockstep)
        self.plant = body.plant
        self.frame_id = p['body_frame_id']
        self.finished = Future()
        self.lockstep = Lockstep(p['lockstep_timeout'], now=time.monotonic())
        sensor_frame = p['imu_frame_id'] or self.frame_id
        self._imu = imu_encoder(sensor_frame, p['gyro_noise_std'] ** 2)
        self._sample = self._field = b''  # the latest Imu and MagneticField, serialized
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self.mag_pub = None
        self._topic, kind, decoder = COMMANDS[p['actuation']]  # what drives the body
        self._decode, self._take = decoder().decode, body.take_command
        sub = self.create_subscription(kind, self._topic, self._on_command, RELIABLE, raw=True)
        self.authority = Authority(self, p, on_block=self._hold_zero, status=self._orbit_status)
        self._orbit_reported = False
        self._admit = self.authority.guard(sub)  # one command source (command_source)
        if body.field is not None:
            self._mag = magnetic_field_encoder(sensor_frame, p['mag_noise_std'] ** 2).encode
            self.mag_pub = self.create_publisher(MagneticField, 'imu/mag', RELIABLE)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        pace = self._check_lockstep if self._lockstep else self._pace
        self.pacing_timer = self.create_timer(self._pacing_period(), pace, clock=steady)
        self._publish_state()

    steps = property(lambda self: self.body.steps)
    missed_replies = property(lambda self: self.lockstep.missed)
    rejected_frames = property(lambda self: self.body.rejected_frames)
    malformed = property(lambda self: self.body.malformed)

    def _pacing_period(self) -> float:
        return (self.lockstep.poll_period if self._lockstep
                else self.body.period_ns / NS_PER_S / self.params['real_time_factor'])

    def _on_parameters(self, changed: set[str]) -> None:
        self.lockstep.timeout = self.params['lockstep_timeout']
        self.body.command_watchdog.timeout = self.params['wrench_timeout']
        self.pacing_timer.timer_period_ns = int(round(self._pacing_period() * NS_PER_S))

    def _publish_state(self) -> None:
        """/clock and the gyro sample of the current state; its reply is awaited now."""
        self._publish_clock()
        field = self.body.measure_field()  # before imu: the controller pairs it with the next
        if field is not None:
            self._field = self._mag(self.body.sim_ns, *field)
            self.mag_pub.publish(self._field)
        elif self.body.orbit_stopped is not None and not self._orbit_reported:
            self._orbit_reported = True
            self.get_logger().error(f'orbit stopped: {self.body.orbit_stopped}; no field '
                                    'torque and no imu/mag from now on')
            self.authority.publish()
        sample = self.body.measure()
        if sample is not None:
            self._sample = self._imu.encode(sample.stamp_ns, sample.quaternion, sample.omega)
            self.imu_pub.publish(self._sample)
        self.lockstep.sent(self.body.sim_ns, time.monotonic())

    def _orbit_status(self) -> tuple[int, str, list[tuple[str, str]]]:
        """ERROR once the orbit has stopped (a propagator error mid-run), else OK."""
        stopped = self.body.orbit_stopped
        if stopped is None:
            return Level.OK, 'ok', []
        return Level.ERROR, f'orbit stopped: {stopped}', [('orbit', 'stopped')]

    def _publish_clock(self) -> None:
        # volatile: with no reader matched now publishing is pure cost (10–20 µs per step)
        if self.clock_pub.get_subscription_count():
            self.clock_pub.publish(wire.encode_clock(self.body.sim_ns))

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
        """:meth:`SimulatorCore.report`, as logged and written by msm_graph."""
        return self.body.report(summary, self.lockstep)

    def _hold_zero(self) -> None:
        """Blocked (command_source): realtime holds zero torque; lockstep takes no command,
        the timeout steps with zero torque (counted as missed; docs/faults-and-security.md)."""
        self.body.torque = self.body.dipole = (0.0, 0.0, 0.0)

    def _on_command(self, raw: bytes) -> None:
        """One command sample (serialized) turned into its torque by the body."""
        if not self._admit():  # blocked: a second source or an unauthorised one
            return
        try:
            stamp, frame_id, *values = self._decode(raw)
        except wire.WireError as err:
            stamp, (torque, reason) = 0, self.body.malformed_command(str(err))
        else:
            torque, reason = self._take(frame_id, values)
        if torque is None:
            self.get_logger().warn(f'{self._topic} rejected: {reason}',
                                   throttle_duration_sec=LOG_PERIOD)
        elif not self._lockstep:
            resumed = self.body.hold_command(torque, now=time.monotonic())
            if resumed is not None:
                self.get_logger().info(f'{self._topic}: {resumed}')
        elif self.lockstep.reply(stamp):
            self._step(torque)

    def _pace(self) -> None:
        """realtime: one step with the held torque (zero once wrench_timeout expired it)."""
        expired = self.body.poll(time.monotonic())
        if expired is not None:
            self.get_logger().warn(f'{self._topic}: {expired}')
        self._step(self.body.held_torque())

    def _check_lockstep(self) -> None:
        poll = self.lockstep.poll(time.monotonic())
        if poll is Poll.RESEND_AND_LOG:
            self.get_logger().info(f'waiting for a controller to answer on {self._topic}')
        if poll in (Poll.RESEND, Poll.RESEND_AND_LOG):
            self._publish_clock()  # the very same first sample: the controller knows it
            if self.mag_pub is not None:
                self.mag_pub.publish(self._field)
            self.imu_pub.publish(self._sample)
            self.lockstep.resent(time.monotonic())
        elif poll is Poll.TIMEOUT:
            self.get_logger().warn(
                f'no {self._topic} for t = {self.body.sim_ns / NS_PER_S:.3f} s within '
                f'{self.lockstep.timeout} s; stepping with zero torque '
                f'({self.missed_replies} missed)', throttle_duration_sec=LOG_PERIOD)
            self._step((0.0, 0.0, 0.0))


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    node = SimulatorNode()
    runtime.run(node, node.finished)


if __name__ == '__main__':
    main()
