# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node ``msm_controller``: the metriplectic servo-motor on a ROS graph, ready for a real IMU.

``imu`` (sensor_msgs/Imu) in, ``wrench`` (geometry_msgs/WrenchStamped, body frame) out with
the sample's stamp; with ``actuation: magnetorquer`` also ``imu/mag`` (MagneticField) in and
``magnetorquer/dipole`` (Vector3Stamped) out first. The per-sample logic (eq. tau.servo.L and
its stages): :class:`msm_ros.controller.core.ControllerCore`; with ``visualization``, ``pose`` and
``markers`` of the body as the imu reports it (docs/visualization.md); all topics as bytes:
:mod:`msm_ros.nodes.wire`. Also ``/diagnostics`` and ``~/parameters`` (JSON of
:func:`~msm_ros.servo.spec.parameters_json`, for ``msm_logger`` and replay).
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, MagneticField

from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import check_controller, controller_specs
from msm_ros.nodes import runtime, wire
from msm_ros.nodes.authority import Authority
from msm_ros.nodes.conversions import ScenePublisher, diagnostic_array, qos_profile
from msm_ros.nodes.parameters import ParameterRecords, ParameterSet
from msm_ros.servo.core import LOG_PERIOD

__all__ = ['ControllerNode', 'main']

#: The replies the sample path tells apart (a member read from its class costs ~0.2 µs).
_PUBLISH, _REJECT, _RESEND = Action.PUBLISH, Action.REJECT, Action.RESEND


class ControllerNode(runtime.Managed, Node):
    """Thin shell: Imu bytes → :class:`ControllerCore` → WrenchStamped bytes.

    A managed node with ``managed: true`` (:class:`~msm_ros.nodes.runtime.Managed`).
    """

    def __init__(self, **kwargs) -> None:
        Node.__init__(self, 'msm_controller', **kwargs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock = self.get_clock()  # ROS time (sim time under use_sim_time), for latency
        self.qos_incompatible = 0
        managed = self.init_lifecycle()
        self.params = ParameterSet(self, controller_specs(), on_change=self._configure,
                                   check=check_controller,
                                   reconfigurable=self.unconfigured if managed else None)
        self.start()

    def build(self) -> None:
        """The core, topics and timers from the parameters (configure)."""
        p = self.params
        p.check_all()
        self.core = ControllerCore.from_parameters(p.values, now=time.monotonic())
        self.core.warm()
        if (problem := self.core.inertia.physical_problem) is not None:
            self.get_logger().warning(f'inertia: {problem}')
        self._decode = wire.ImuDecoder().decode
        self._encode = wire.WrenchEncoder(p['body_frame_id']).encode
        self._answer = b''  # the last wrench published for a sample, serialized
        incompatible = self._on_incompatible
        imu_qos = qos_profile(p['imu_qos_reliability'], p['imu_qos_depth'])
        wrench_qos = qos_profile(p['wrench_qos_reliability'], p['wrench_qos_depth'])
        self.wrench_pub = self.command_publisher(
            WrenchStamped, 'wrench', wrench_qos,
            event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible))
        self.authority = Authority(self, p, on_block=self._publish_zero,
                                   report=self._publish_diagnostics)
        self._admit = self.authority.guard(self.create_subscription(  # raw: Imu as bytes
            Imu, 'imu', self._on_imu, imu_qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible)))
        self.dipole_pub = self._dipole = None  # the last dipole published, serialized
        if self.core.magnetorquer is not None:  # magnetorquer/dipole out, imu/mag in
            self._encode_dipole = wire.Vector3StampedEncoder(p['body_frame_id']).encode
            self._decode_field = wire.MagneticFieldDecoder().decode
            self.dipole_pub = self.command_publisher(Vector3Stamped, 'magnetorquer/dipole',
                                                     wrench_qos)
            self._admit_field = self.authority.guard(self.create_subscription(
                MagneticField, 'imu/mag', self._on_field, imu_qos, raw=True))
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.records = ParameterRecords(self, p)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics,
                          clock=self._steady)
        self._watchdog_timer = None
        self._restart_watchdog()
        self._publish_parameters(set(p.values))
        self._view = (ScenePublisher(self, p, self.core.inertia, self.core.law.target)
                      if p['visualization'] else None)

    def publish_zero(self, stamp_ns: int | None = None) -> None:
        """Zero dipole and torque, stamped as the last sample (the lifecycle's zero)."""
        last = self.core.guard.last_stamp
        self._publish_zero(last if stamp_ns is None else stamp_ns)

    def _on_field(self, raw: bytes) -> None:
        # inactive, or blocked (a second imu/mag source or another one)
        if not self.active or not self._admit_field():
            return
        try:
            stamp, frame_id, x, y, z = self._decode_field(raw)
        except wire.WireError as err:
            self.get_logger().warning(f'imu/mag ignored (malformed): {err}',
                                   throttle_duration_sec=LOG_PERIOD)
            return
        log = self.core.on_field(stamp, frame_id, (x, y, z), now=time.monotonic())
        if log is not None:
            self.get_logger().warning(log)

    def _publish_dipole(self, stamp_ns: int | None, dipole) -> None:
        """The dipole (A·m², body frame) stamped ``stamp_ns`` (None: the same as last)."""
        if self.dipole_pub is None or dipole is None:
            return
        if stamp_ns is not None:
            self._dipole = self._encode_dipole(stamp_ns, *dipole)
        self.dipole_pub.publish(self._dipole)

    def _configure(self, changed: set[str]) -> None:
        """Apply changed parameters at once (on every accepted set; unconfigured: on configure)."""
        if self.unconfigured():
            return
        self.core.configure(self.params.values, changed)
        if 'imu_timeout' in changed:
            self._restart_watchdog()
        self._publish_parameters(changed)

    def _publish_parameters(self, changed: set[str]) -> None:
        self.records.publish(changed, after_stamp_ns=self.core.guard.last_stamp)

    def _restart_watchdog(self) -> None:
        if self._watchdog_timer is not None:
            self.destroy_timer(self._watchdog_timer)
        # polled 4× per timeout: the zero torque follows the last sample within 1.25×
        self._watchdog_timer = self.create_timer(
            self.params['imu_timeout'] / 4.0, self._check_watchdog, clock=self._steady)

    def _on_imu(self, raw: bytes) -> None:
        if not self.active:  # managed and inactive: no answer
            return
        try:
            stamp, frame_id, x, y, z = self._decode(raw)
        except wire.WireError as err:  # no Imu: counted as a rejection, no torque
            stamp, reply = 0, self.core.on_malformed(str(err), now=time.monotonic())
        else:
            if not self._admit() or self.authority.blocking:  # zero torque for this sample
                self._publish_zero(stamp)
                return
            if self.params['wrench_subscribers'] and self._unheard():
                return
            clock = self._clock  # ROS time now, ns: the system clock unless sim time is on
            received = clock.now().nanoseconds if clock.ros_time_is_active else time.time_ns()
            reply = self.core.on_sample(stamp, frame_id, (x, y, z), now=time.monotonic(),
                                            received_ns=received)
        action = reply.action
        if action is not _REJECT:  # the dipole first: a lockstep simulator awaits it
            self._publish_dipole(stamp if action is _PUBLISH else None, reply.dipole)
        if action is _PUBLISH:
            self._answer = self._encode(stamp, *reply.torque)
            self.wrench_pub.publish(self._answer)
            if self._view is not None and self._view.due(stamp):
                self._show(raw, stamp, reply.torque)
        elif action is _RESEND:
            self.wrench_pub.publish(self._answer)  # the same answer again, not a new torque
        if reply.log is not None:
            logger = self.get_logger()
            (logger.warning if action is _REJECT else logger.info)(reply.log)

    def _show(self, raw: bytes, stamp: int, torque) -> None:
        """The scene of a real body: the sample's orientation, L = σω, the torque answered.

        The orientation is turned to the body's by ``sensor_to_body``; ω is the core's body ω.
        """
        orientation = deserialize_message(raw, Imu).orientation
        attitude = Rotation.from_quat([orientation.x, orientation.y, orientation.z,
                                       orientation.w]) * self.core.mounting.rotation.inv()
        momentum = self.core.inertia.angular_momentum(self.core.omega)
        self._view.publish(stamp, attitude.as_quat(), momentum, torque)

    def _unheard(self) -> bool:
        """Whether fewer than ``wrench_subscribers`` subscriptions would hear an answer now.

        A recorder that discovers the controller late would miss it: the sample is left
        unanswered.
        """
        wanted = self.params['wrench_subscribers']
        matched = self.wrench_pub.get_subscription_count()
        if matched >= wanted:
            return False
        self.get_logger().warning(f'imu sample not answered: wrench has {matched} of '
                                  f'{wanted} subscribers (wrench_subscribers)',
                                  throttle_duration_sec=LOG_PERIOD)
        return True

    def _publish_zero(self, stamp_ns: int | None = None) -> None:
        """Zero dipole and torque stamped ``stamp_ns`` (None: now) while imu or imu/mag is blocked.

        An explicit zero, not silence, which a holding actuator would read as the last torque until
        its own timeout.
        """
        stamp_ns = self._clock.now().nanoseconds if stamp_ns is None else stamp_ns
        self._publish_dipole(stamp_ns, (0.0, 0.0, 0.0))
        self.wrench_pub.publish(self._encode(stamp_ns, 0.0, 0.0, 0.0))

    def _check_watchdog(self) -> None:
        self.records.announce()
        if not self.active:  # its zero went out on deactivate
            return
        reply = self.core.poll(time.monotonic())
        if reply is not None:  # stamped as the last sample (sim time in a simulation)
            stamp = reply.stamp_ns
            stamp = self._clock.now().nanoseconds if stamp is None else stamp
            self._publish_dipole(stamp, reply.dipole)
            self.wrench_pub.publish(self._encode(stamp, *reply.torque))
            self.get_logger().warning(reply.log)

    def _on_incompatible(self, event) -> None:
        self.qos_incompatible += 1
        self.get_logger().error(
            f'incompatible QoS with a peer (policy {event.last_policy_kind}, '
            f'{event.total_count} in total): its messages are dropped')

    def _publish_diagnostics(self) -> None:
        level, message, values = self.authority.merge(*self.core.diagnostics(
            time.monotonic(), qos_incompatible=self.qos_incompatible))
        self.diagnostics_pub.publish(diagnostic_array(
            f'{self.get_name()}: imu → wrench', level, message, values,
            hardware_id=self.core.guard.frame_id, stamp=self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> None:
    """Run the ``msm_controller`` executable."""
    runtime.init(args)
    runtime.run(ControllerNode())


if __name__ == '__main__':
    main()
