# SPDX-License-Identifier: Apache-2.0
"""Node ``allocator`` (executable ``msm_allocator``): the MSM body torque to N actuators.

Subscribes ``wrench`` (geometry_msgs/WrenchStamped, torque in N·m, body frame) and publishes,
with its stamp, ``commands`` (std_msgs/Float64MultiArray, one value per ``joints`` entry:
ros2_control's JointGroupEffortController convention) and ``joint_commands``
(sensor_msgs/JointState). The allocation (minimum norm, one common saturation factor so that τ·ω
= 0 survives, eq. tau.servo.L) is :class:`~msm_ros.allocator.core.AllocatorCore`'s; with
``actuator_type: wheels`` it also takes ``joint_states`` and ``imu`` and commands reaction-wheel
motor torques (:mod:`msm_ros.allocator.wheels`). Details: docs/actuation.md (Through ROS).
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray

from msm_ros.allocator.core import AllocatorCore, AllocatorReply
from msm_ros.allocator.parameters import allocator_specs, check_allocator
from msm_ros.nodes import runtime
from msm_ros.nodes.authority import Authority
from msm_ros.nodes.conversions import diagnostic_array, stamp_to_ns
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.nodes.wire import JointCommandsEncoder, WireError, WrenchDecoder

__all__ = ['AllocatorNode', 'main', 'RELIABLE']

#: QoS of wrench, commands and joint_commands: reliable, keep last 10 (the lockstep topics).
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class AllocatorNode(runtime.Managed, Node):
    """Thin shell: WrenchStamped → :class:`AllocatorCore` → Float64MultiArray + JointState.

    A managed node with ``managed: true`` (:class:`~msm_ros.nodes.runtime.Managed`).
    """

    def __init__(self, **kwargs) -> None:
        Node.__init__(self, 'allocator', **kwargs)
        managed = self.init_lifecycle()
        self.params = ParameterSet(self, allocator_specs(), on_change=lambda _: self._configure(),
                                   check=check_allocator,
                                   reconfigurable=self.unconfigured if managed else None)
        self.start()

    def build(self) -> None:
        """The core, topics and timer from the parameters (configure)."""
        p = self.params
        self.core = AllocatorCore(p.values, now=time.monotonic())
        self._decode = WrenchDecoder().decode
        self._encode = JointCommandsEncoder(p['body_frame_id'], self.core.joints).encode
        self._stamp: int | None = None  # of the last wrench answered
        self.commands_pub = self.command_publisher(Float64MultiArray, 'commands', RELIABLE)
        self.joint_commands_pub = self.command_publisher(JointState, 'joint_commands',
                                                         RELIABLE)
        sub = self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, RELIABLE,
                                       raw=True)
        self.authority = Authority(self, p, on_block=self._publish_zero,
                                   report=self._publish_diagnostics)
        self._admit = self.authority.guard(sub)  # one wrench source (command_source)
        if self.core.wheels is not None:  # the state the wheel torques need
            states = self.create_subscription(JointState, 'joint_states', self._on_joint_states,
                                              RELIABLE)
            self._admit_states = self.authority.guard(states)  # one joint_states source
            self.create_subscription(Imu, 'imu', self._on_imu, RELIABLE)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish_zero(self, stamp_ns: int | None = None) -> None:
        """Zero commands, stamped as the last wrench answered (the lifecycle's zero)."""
        self._publish_zero(self._stamp if stamp_ns is None else stamp_ns)

    def _configure(self) -> None:
        if not self.unconfigured():  # unconfigured: applied on configure
            self.core.configure(self.params.values)

    def _publish(self, stamp: int | None, commands) -> None:
        """``commands`` (joints order) on both outputs, stamped ``stamp`` (ns; None: now)."""
        stamp = self.get_clock().now().nanoseconds if stamp is None else stamp
        self._stamp = stamp
        commands, joint_commands = self._encode(stamp, commands)
        self.commands_pub.publish(commands)
        self.joint_commands_pub.publish(joint_commands)

    def _publish_zero(self, stamp: int | None = None) -> None:
        """Zero commands: blocked (a second wrench source or an unauthorised one)."""
        self._publish(stamp, [0.0] * len(self.core.joints))

    def _on_wrench(self, raw: bytes) -> None:
        if not self.active:  # managed and inactive: no commands
            return
        now = time.monotonic()
        try:
            stamp, frame_id, tx, ty, tz = self._decode(raw)
        except WireError as err:  # no WrenchStamped: counted, nothing published
            reply = self.core.malformed(str(err), now=now)
        else:
            if not self._admit():  # blocked: zero commands, each with its wrench's stamp
                self._publish_zero(stamp)
                return
            reply = self.core.on_wrench(frame_id, (tx, ty, tz), now=now, stamp=stamp)
            if reply.commands is not None:
                self._publish(stamp, reply.commands)
        if reply.log is not None:
            self.get_logger().warning(reply.log)

    def _on_joint_states(self, message: JointState) -> None:
        """Wheel speeds (velocity, rad/s); a blocked source counts as no state."""
        if not self.active or not self._admit_states():
            return
        self._answer(self.core.on_wheel_state(
            stamp_to_ns(message.header.stamp), list(message.name), list(message.velocity),
            now=time.monotonic()))

    def _on_imu(self, message: Imu) -> None:
        if not self.active:
            return
        w = message.angular_velocity
        self._answer(self.core.on_imu(stamp_to_ns(message.header.stamp), (w.x, w.y, w.z),
                                       now=time.monotonic()))

    def _answer(self, reply: AllocatorReply | None) -> None:
        """Publish the commands of a wrench that waited for its wheel state; log a refusal."""
        if reply is None:
            return
        if reply.commands is not None:
            self._publish(reply.stamp, reply.commands)
        if reply.log is not None:
            self.get_logger().warning(reply.log)

    def _publish_diagnostics(self) -> None:
        level, message, values = self.authority.merge(*self.core.diagnostics(time.monotonic()))
        self.diagnostics_pub.publish(diagnostic_array(
            f'{self.get_name()}: wrench → commands', level, message, values,
            hardware_id=', '.join(self.core.joints), stamp=self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> None:
    """Run the ``msm_allocator`` executable."""
    runtime.init(args)
    runtime.run(AllocatorNode())


if __name__ == '__main__':
    main()
