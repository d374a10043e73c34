"""Node ``msm_controller``: the metriplectic servo-motor on a ROS graph, ready for a real IMU.

Subscribes ``imu`` (sensor_msgs/Imu; only ``angular_velocity`` is used, rad/s, in the
sensor frame ``imu_frame_id``) and publishes ``wrench`` (geometry_msgs/WrenchStamped:
torque in N·m in the body frame ``body_frame_id``, force zero) with the IMU sample's stamp,
so a lockstep simulator can pair them. What happens per sample (guard, exact re-send,
rest-bias estimation, mounting, bias, low-pass, τ_servo of eq. tau.servo.L, slew, |τ| limit,
energy-conserving hold, watchdog) is :class:`msm_ros.servo.pipeline.ServoPipeline`; this
shell wires parameters and publishes. Both topics stay serialized (:mod:`~msm_ros.nodes.wire`):
``imu`` is taken raw (stamp, frame_id and ω read), the wrench published as bytes (a re-send
publishes the same bytes again); bytes that are no Imu are rejected as ``malformed``. With
every stage off a sample is 3 Python floats from Imu to wrench (docs/performance.md).

With ``actuation: magnetorquer`` it also subscribes ``imu/mag`` (sensor_msgs/MagneticField,
T, sensor frame ``imu_frame_id``) and publishes ``magnetorquer/dipole``
(geometry_msgs/Vector3Stamped, A·m², body frame, the IMU sample's stamp) before the wrench,
which then carries m × B_measured (:mod:`msm_ros.servo.magnetorquer_stage`).

``/diagnostics`` (diagnostic_msgs/DiagnosticArray) reports the state every
``diagnostics_period`` s. ``~/parameters`` (std_msgs/String, reliable) carries every
parameter value as JSON (:func:`~msm_ros.servo.parameters.parameters_json`), published at
start-up, after each accepted change and to each new subscriber: ``msm_logger`` records
it, and ``msm_analyze --replay`` rebuilds this very pipeline from it.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, MagneticField
from std_msgs.msg import String

from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import diagnostic_array, qos_profile, set_stamp, stamp_to_ns
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.nodes.wire import ImuDecoder, WireError, WrenchEncoder
from msm_ros.servo.input_guard import Rejection
from msm_ros.servo.parameters import controller_specs, parameters_json
from msm_ros.servo.pipeline import LOG_PERIOD, Action, ServoPipeline

__all__ = ['ControllerNode', 'main', 'PARAMETERS_QOS']

#: QoS of ``~/parameters``. Not transient local: with rmw_fastrtps in one process (msm_graph)
#: such a writer at times delivers nothing at all; a new subscriber gets the latest record
#: re-sent instead, at the next watchdog poll (the EventsExecutor serves no matched events).
PARAMETERS_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class ControllerNode(Node):
    """Thin shell: Imu bytes → :class:`ServoPipeline` → WrenchStamped bytes."""

    def __init__(self, **kwargs) -> None:
        super().__init__('msm_controller', **kwargs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock = self.get_clock()  # ROS time (sim time under use_sim_time), for latency
        self._watchdog_timer = None
        self.qos_incompatible = 0
        self.params = p = ParameterSet(self, controller_specs(), on_change=self._configure)
        self.pipeline = ServoPipeline.from_parameters(p.values, now=time.monotonic())
        self._decode = ImuDecoder().decode
        self._encode = WrenchEncoder(p['body_frame_id']).encode
        self._answer = b''  # the last wrench published for a sample, serialized
        incompatible = self._on_incompatible
        self.wrench_pub = self.create_publisher(
            WrenchStamped, 'wrench', qos_profile(p['wrench_qos_reliability'],
                                                 p['wrench_qos_depth']),
            event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible))
        self.create_subscription(  # raw: the callback gets the serialized Imu as bytes
            Imu, 'imu', self._on_imu, qos_profile(p['imu_qos_reliability'], p['imu_qos_depth']),
            raw=True, event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible))
        self._dipole = self.dipole_pub = None
        if self.pipeline.magnetorquer is not None:
            self._subscribe_field(p)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._record, self._subscribers = String(), 0
        self.parameters_pub = self.create_publisher(String, '~/parameters', PARAMETERS_QOS)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics,
                          clock=self._steady)
        self._restart_watchdog()
        self._publish_parameters(set(p.values))

    def _subscribe_field(self, p: ParameterSet) -> None:
        """``actuation: magnetorquer``: imu/mag in (IMU QoS), magnetorquer/dipole out."""
        self._dipole = Vector3Stamped()
        self._dipole.header.frame_id = p['body_frame_id']
        self.dipole_pub = self.create_publisher(
            Vector3Stamped, 'magnetorquer/dipole',
            qos_profile(p['wrench_qos_reliability'], p['wrench_qos_depth']))
        self.create_subscription(MagneticField, 'imu/mag', self._on_field,
                                 qos_profile(p['imu_qos_reliability'], p['imu_qos_depth']))

    def _on_field(self, msg: MagneticField) -> None:
        b = msg.magnetic_field
        log = self.pipeline.on_field(stamp_to_ns(msg.header.stamp), msg.header.frame_id,
                                     (b.x, b.y, b.z), now=time.monotonic())
        if log is not None:
            self.get_logger().warn(log)

    def _publish_dipole(self, stamp_ns: int | None, dipole) -> None:
        """The dipole (A·m², body frame) stamped ``stamp_ns`` (None: the same as last)."""
        if self._dipole is None or dipole is None:
            return
        if stamp_ns is not None:
            set_stamp(self._dipole.header.stamp, stamp_ns)
            v = self._dipole.vector
            v.x, v.y, v.z = dipole
        self.dipole_pub.publish(self._dipole)

    def _configure(self, changed: set[str]) -> None:
        """Apply changed parameters at once (on every accepted set)."""
        self.pipeline.configure(self.params.values, changed)
        if 'imu_timeout' in changed:
            self._restart_watchdog()
        self._publish_parameters(changed)

    def _restart_watchdog(self) -> None:
        if self._watchdog_timer is not None:
            self.destroy_timer(self._watchdog_timer)
        # polled 4× per timeout: the zero torque follows the last sample within 1.25×
        self._watchdog_timer = self.create_timer(
            self.params['imu_timeout'] / 4.0, self._check_watchdog, clock=self._steady)

    def _publish_parameters(self, changed: set[str]) -> None:
        self._record = String(data=parameters_json(
            self.params.raw, changed, node=self.get_fully_qualified_name(),
            after_stamp_ns=self.pipeline.guard.last_stamp))
        self.parameters_pub.publish(self._record)

    def _announce(self) -> None:
        """A new subscriber (the logger) gets the latest record; the others get it twice,
        which :func:`~msm_ros.bag.replay.recorded_parameters` drops."""
        subscribers = self.parameters_pub.get_subscription_count()
        if subscribers > self._subscribers:
            self.parameters_pub.publish(self._record)
        self._subscribers = subscribers

    def _on_imu(self, raw: bytes) -> None:
        try:
            stamp, frame_id, x, y, z = self._decode(raw)
        except WireError as err:  # no Imu: counted as a rejection, no torque
            counts = self.pipeline.guard.counts
            counts[Rejection.MALFORMED] += 1
            self.get_logger().warn(f'imu rejected (malformed): {err}; '
                                   f'{counts[Rejection.MALFORMED]} so far',
                                   throttle_duration_sec=LOG_PERIOD)
            return
        clock = self._clock  # ROS time now, ns: the system clock unless sim time is active
        received = clock.now().nanoseconds if clock.ros_time_is_active else time.time_ns()
        reply = self.pipeline.on_sample(stamp, frame_id, (x, y, z), now=time.monotonic(),
                                        received_ns=received)
        action = reply.action
        if action is not Action.REJECT:  # the dipole first: a lockstep simulator awaits it
            self._publish_dipole(stamp if action is Action.PUBLISH else None, reply.dipole)
        if action is Action.PUBLISH:
            self._answer = self._encode(stamp, *reply.torque)
            self.wrench_pub.publish(self._answer)
        elif action is Action.RESEND:
            self.wrench_pub.publish(self._answer)  # the same answer again, not a new torque
        if reply.log is not None:
            logger = self.get_logger()
            (logger.warn if action is Action.REJECT else logger.info)(reply.log)

    def _check_watchdog(self) -> None:
        self._announce()
        reply = self.pipeline.poll(time.monotonic())
        if reply is not None:
            now = self.get_clock().now().nanoseconds
            self._publish_dipole(now, reply.dipole)
            self.wrench_pub.publish(self._encode(now, *reply.torque))
            self.get_logger().warn(reply.log)

    def _on_incompatible(self, event) -> None:
        self.qos_incompatible += 1
        self.get_logger().error(
            f'incompatible QoS with a peer (policy {event.last_policy_kind}, '
            f'{event.total_count} in total): its messages are dropped')

    def _publish_diagnostics(self) -> None:
        level, message, values = self.pipeline.diagnostics(
            time.monotonic(), qos_incompatible=self.qos_incompatible)
        self.diagnostics_pub.publish(diagnostic_array(
            f'{self.get_name()}: imu → wrench', level, message, values,
            hardware_id=self.pipeline.guard.frame_id, stamp=self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    runtime.run(ControllerNode())


if __name__ == '__main__':
    main()
