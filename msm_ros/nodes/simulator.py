# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node ``simulator``: the rigid body under the torque it is commanded, ``imu`` and ``/clock``.

The command is ``wrench`` (geometry_msgs/WrenchStamped), or by ``actuation``
``joint_commands`` (sensor_msgs/JointState; with ``wheels`` also ``joint_states`` out,
published just before each ``imu`` with its stamp) or ``magnetorquer/dipole``
(geometry_msgs/Vector3Stamped, with ``imu/mag``, sensor_msgs/MagneticField, published just
before each ``imu`` with its stamp). With ``visualization``, ``pose`` and ``markers`` (frame
world) every ``visualization_period`` s of sim time (docs/visualization.md). Body, sensors and
what a command is worth:
:class:`msm_ros.simulator.core.SimulatorCore`; ``lockstep`` and ``realtime``:
:mod:`msm_ros.simulator.lockstep`; all topics as bytes: :mod:`msm_ros.nodes.wire`.
"""

from __future__ import annotations

import json
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState, MagneticField

from msm_ros.nodes import runtime, wire
from msm_ros.nodes.authority import DIAGNOSTICS_PERIOD, Authority
from msm_ros.nodes.conversions import (
    ScenePublisher,
    diagnostic_array,
    imu_encoder,
    magnetic_field_encoder,
    set_stamp,
)
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.servo.core import LOG_PERIOD
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.lockstep import Lockstep, Poll
from msm_ros.simulator.pacing import Pacer
from msm_ros.simulator.parameters import check_simulator, simulator_specs
from msm_ros.simulator.summary import RunSummary
from msm_ros.units import NS_PER_S

__all__ = ['SimulatorNode', 'main', 'RELIABLE']

#: QoS of the lockstep topics: reliable, keep last 10, volatile.
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: The command topic, its type and decoder by ``actuation``.
COMMANDS = {'wrench': ('wrench', WrenchStamped, wire.WrenchDecoder),
            'motors': ('joint_commands', JointState, wire.JointStateDecoder),
            'wheels': ('joint_commands', JointState, wire.JointStateDecoder),
            'magnetorquer': ('magnetorquer/dipole', Vector3Stamped, wire.Vector3StampedDecoder)}

#: s the finished simulator waits for reliable readers to acknowledge its last samples.
FINAL_ACK_TIMEOUT = 2.0


class SimulatorNode(Node):
    """Thin shell around :class:`SimulatorCore` (:attr:`body`) and :class:`Lockstep`.

    :attr:`finished` completes at ``duration``. ``log_summary=False`` leaves the end-of-run summary
    to the caller (msm_graph prints one).
    """

    def __init__(self, *, log_summary: bool = True, **kwargs) -> None:
        super().__init__('simulator', **kwargs)
        self._log_summary = log_summary
        self.params = p = ParameterSet(self, simulator_specs(),
                                       on_change=self._on_parameters, check=check_simulator)
        self._lockstep = p['mode'] == 'lockstep'
        self.core = body = SimulatorCore(p.values, lockstep=self._lockstep)
        body.warm()
        self.plant = body.plant
        if (problem := body.plant.inertia.physical_problem) is not None:
            self.get_logger().warning(f'inertia: {problem}')
        self.frame_id = p['body_frame_id']
        self.finished = Future()
        self.lockstep = Lockstep(p['lockstep_timeout'], now=time.monotonic())
        sensor_frame = p['imu_frame_id'] or self.frame_id
        self._imu = imu_encoder(sensor_frame, p['gyro_noise_std'] ** 2)
        self._sample = self._field = b''  # the latest Imu and MagneticField, serialized
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self.mag_pub = self.wheels_pub = None
        self._wheel_state: JointState | None = None
        if body.wheels is not None:  # before imu, with its stamp: the allocator pairs them
            self.wheels_pub = self.create_publisher(JointState, 'joint_states', RELIABLE)
        self._topic, kind, decoder = COMMANDS[p['actuation']]  # what drives the body
        self._decode, self._take = decoder().decode, body.take_command
        sub = self.create_subscription(kind, self._topic, self._on_command, RELIABLE, raw=True)
        # realtime: one status, the pacing's with command authority's (and the orbit's) folded in
        self.authority = Authority(self, p, on_block=self._hold_zero, status=self._orbit_status,
                                   report=None if self._lockstep else self._publish_diagnostics)
        self._orbit_reported = False
        self._admit = self.authority.guard(sub)  # one command source (command_source)
        if body.field is not None:
            self._mag = magnetic_field_encoder(sensor_frame, p['mag_noise_std'] ** 2).encode
            self.mag_pub = self.create_publisher(MagneticField, 'imu/mag', RELIABLE)
        self._view = None
        if p['visualization']:
            axes = body.plant.inertia.paper_axes
            self._view = ScenePublisher(self, p, body.plant.inertia, {
                'major': axes[0], 'minor': axes[2]}.get(p['visualization_target']))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        pace = self._check_lockstep if self._lockstep else self._pace
        # realtime: steps by deadline from the first tick on
        self.pacer = Pacer(self._pacing_period())
        self.pacing_timer = self.create_timer(self._pacing_period(), pace, clock=steady)
        if not self._lockstep:  # pacing overruns and slips
            self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
            self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, clock=steady)
        self._publish_state()

    steps = property(lambda self: self.core.steps)
    missed_replies = property(lambda self: self.lockstep.missed)
    rejected_frames = property(lambda self: self.core.rejected_frames)
    malformed = property(lambda self: self.core.malformed)

    def _pacing_period(self) -> float:
        return (self.lockstep.poll_period if self._lockstep
                else self.core.period_ns / NS_PER_S / self.params['real_time_factor'])

    def _on_parameters(self, changed: set[str]) -> None:
        """Apply the run-time parameters just set (``changed``: their names)."""
        self.lockstep.timeout = self.params['lockstep_timeout']
        self.core.command_watchdog.timeout = self.params['wrench_timeout']
        self.pacing_timer.timer_period_ns = int(round(self._pacing_period() * NS_PER_S))
        if not self._lockstep and 'real_time_factor' in changed:
            self.pacer.retime(self._pacing_period(), now=time.monotonic())

    def _publish_state(self) -> None:
        """/clock and the gyro sample of the current state; its reply is awaited now."""
        self._publish_clock()
        field = self.core.measure_field()  # before imu: the controller pairs it with the next
        if field is not None:
            self._field = self._mag(self.core.sim_ns, *field)
            self.mag_pub.publish(self._field)
        elif self.core.orbit_stopped is not None and not self._orbit_reported:
            self._orbit_reported = True
            self.get_logger().error(f'orbit stopped: {self.core.orbit_stopped}; no field '
                                    'torque and no imu/mag from now on')
            self._report_status()
        wheels = self.core.measure_wheels()
        if wheels is not None and self.wheels_pub is not None:
            self._wheel_state = self._joint_state(*wheels)
            self.wheels_pub.publish(self._wheel_state)
        sample = self.core.measure()
        if sample is not None:
            self._sample = self._imu.encode(sample.stamp_ns, sample.quaternion, sample.omega)
            self.imu_pub.publish(self._sample)
        self.lockstep.sent(self.core.sim_ns, time.monotonic())
        if self._view is not None and self._view.due(self.core.sim_ns):
            self._publish_view()  # after imu: the controller works meanwhile

    def _publish_view(self) -> None:
        """``pose`` and ``markers`` of the current state, stamped with its sim time."""
        plant, torque = self.plant, self.core.torque
        self._view.publish(self.core.sim_ns, plant.quaternion, plant.momentum,
                           torque if len(torque) == 3 else (0.0, 0.0, 0.0))  # wheels: motors

    def _joint_state(self, names, positions, velocities, efforts) -> JointState:
        """joint_states of the wheels at the current sample time (angle, Ω, applied u)."""
        message = JointState(name=list(names), position=positions, velocity=velocities,
                             effort=efforts)
        set_stamp(message.header.stamp, self.core.sim_ns)
        message.header.frame_id = self.frame_id
        return message

    def _orbit_status(self) -> tuple[int, str, list[tuple[str, str]]]:
        """The core's own status (the orbit's), at the steady clock's now."""
        return self.core.diagnostics(time.monotonic())

    def _publish_clock(self) -> None:
        # volatile: with no reader matched now publishing is pure cost (10–20 µs per step)
        if self.clock_pub.get_subscription_count():
            self.clock_pub.publish(wire.encode_clock(self.core.sim_ns))

    def _step(self, torque: tuple[float, ...]) -> None:
        """Advance one sample period with the body torque τ (N·m) held, then publish."""
        self.core.step(torque)
        self._publish_state()
        if self.core.done:
            self._finish()

    def _finish(self) -> None:
        self.lockstep.stop()
        for timer in list(self.timers):
            timer.cancel()
        # the last samples reach every reliable reader (a recorder, an observer) before the
        # process, which may end now, destroys its writers; bounded, reader-side acks only
        for publisher in (self.imu_pub, self.mag_pub, self.wheels_pub,
                          *(self._view.publishers if self._view else ())):
            if publisher is not None:
                publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT))
        summary = self.summary()
        if self._log_summary:
            self.get_logger().info(f'reached duration {self.core.sim_ns / NS_PER_S:.3f} s\n'
                                   f'{summary.format()}')
            self.get_logger().info('summary: ' + json.dumps(self.report(summary)))
        if not self.finished.done():
            self.finished.set_result(summary)

    def summary(self, gain: float | None = None) -> RunSummary:
        """The run summary so far (:meth:`SimulatorCore.summary`)."""
        return self.core.summary(gain)

    def report(self, summary: RunSummary) -> dict:
        """:meth:`SimulatorCore.report`, as logged and written by msm_graph."""
        report = self.core.report(summary, self.lockstep)
        # commands command authority dropped (a second source, or one not named yet)
        report['blocked_commands'] = sum(a.blocked for a in self.authority.authorities)
        if not self._lockstep:
            report.update(pacing_overruns=self.pacer.overruns,
                          pacing_slipped_steps=self.pacer.slipped)
        return report

    def _hold_zero(self) -> None:
        """Command zero while ``command_source`` blocks the command topic.

        Realtime holds zero torque; lockstep takes no command, the timeout steps with zero torque
        (counted as missed; docs/faults-and-security.md).
        """
        self.core.torque, self.core.dipole = self.core.zero_command, (0.0, 0.0, 0.0)

    def _on_command(self, raw: bytes) -> None:
        """One command sample (serialized) turned into its torque by the body."""
        if not self._admit():  # blocked: a second source or an unauthorised one
            return
        try:
            stamp, frame_id, *values = self._decode(raw)
        except wire.WireError as err:
            stamp, (torque, reason) = 0, self.core.malformed_command(str(err))
        else:
            torque, reason = self._take(frame_id, values)
        if torque is None:
            self.get_logger().warning(f'{self._topic} rejected: {reason}',
                                   throttle_duration_sec=LOG_PERIOD)
        elif not self._lockstep:
            resumed = self.core.hold_command(torque, now=time.monotonic())
            if resumed is not None:
                self.get_logger().info(f'{self._topic}: {resumed}')
        elif self.lockstep.reply(stamp):
            self._step(torque)

    def _pace(self) -> None:
        """Realtime: the steps now due (a late tick catches up), each with the held torque.

        The held torque is zero once wrench_timeout expired it.
        """
        now = time.monotonic()
        for _ in range(self.pacer.due(now)):
            expired = self.core.poll(now)
            if expired is not None:
                self.get_logger().warning(f'{self._topic}: {expired}')
            self._step(self.core.held_torque())
            if self.core.done:
                return

    def _report_status(self) -> None:
        """Publish the node's /diagnostics status now (on a change)."""
        (self.authority.publish if self._lockstep else self._publish_diagnostics)()

    def _publish_diagnostics(self) -> None:
        """Realtime: the pacing's status with the orbit's and command authority's folded in."""
        level, message, values = self.pacer.diagnostics()
        orbit_level, orbit_message, orbit_values = self._orbit_status()
        if orbit_level > level:
            level, message = orbit_level, orbit_message
        level, message, values = self.authority.merge(level, message, [*values, *orbit_values])
        self.diagnostics_pub.publish(diagnostic_array(
            f'{self.get_name()}: realtime pacing', level, message,
            [('steps', str(self.steps)), *values], hardware_id=self.frame_id,
            stamp=self.get_clock().now().to_msg()))

    def _check_lockstep(self) -> None:
        poll = self.lockstep.poll(time.monotonic())
        if poll is Poll.RESEND_AND_LOG:
            self.get_logger().info(f'waiting for a controller to answer on {self._topic}')
        if poll in (Poll.RESEND, Poll.RESEND_AND_LOG):
            self._publish_clock()  # the very same first sample: the controller knows it
            if self.mag_pub is not None:
                self.mag_pub.publish(self._field)
            if self.wheels_pub is not None and self._wheel_state is not None:
                self.wheels_pub.publish(self._wheel_state)
            self.imu_pub.publish(self._sample)
            self.lockstep.resent(time.monotonic())
        elif poll is Poll.TIMEOUT:
            self.get_logger().warning(
                f'no {self._topic} for t = {self.core.sim_ns / NS_PER_S:.3f} s within '
                f'{self.lockstep.timeout} s; stepping with zero torque '
                f'({self.missed_replies} missed)', throttle_duration_sec=LOG_PERIOD)
            self._step(self.core.zero_command)


def main(args: list[str] | None = None) -> None:
    """Run the ``msm_simulator`` executable."""
    runtime.init(args)
    node = SimulatorNode()
    runtime.run(node, node.finished)


if __name__ == '__main__':
    main()
