"""Node ``msm_controller``: the metriplectic servo-motor on a ROS graph.

Subscribes ``imu`` (sensor_msgs/Imu; only ``angular_velocity`` is used, rad/s, in frame
``imu_frame_id``), computes τ_servo (eq. tau.servo.L, :mod:`msm_ros.metriplectic`) and
publishes ``wrench`` (geometry_msgs/WrenchStamped: torque in N·m in ``body_frame_id``, force
zero) with the IMU sample's header stamp, so a lockstep simulator can pair them.
"""

from __future__ import annotations

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu

from msm_ros.metriplectic import metriplectic_torque
from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import from_vector3, to_vector3
from msm_ros.nodes.parameters import ParameterSet, Spec, finite, positive
from msm_ros.nodes.simulator import RELIABLE
from msm_ros.rigid_body import InertiaTensor
from msm_ros.sampled_data import energy_conserving_torque

__all__ = ['ControllerNode', 'main']


def specs() -> list[Spec]:
    return [
        Spec('inertia', [10.0, 5.0, 1.0],
             "Inertia tensor σ, kg·m²: 3 principal moments or 9 entries (row-major, symmetric "
             'positive definite) in the body frame', InertiaTensor.from_values),
        Spec('gain', 0.1, "The paper's 2kC'(L²), s: > 0 aligns L with the major principal "
             'axis, < 0 with the minor one', finite),
        Spec('energy_conserving_hold', False, 'Project τ so that, held for hold_period, it does '
             'no work on the predicted body (msm_ros.sampled_data): no sampled-data H drift',
             bool),
        Spec('hold_period', 0.1, 'Hold interval the wrench is applied for, s (the simulator '
             'control_period)', positive, floating_point_range=(1e-6, 10.0)),
        Spec('hold_step', 0.1, 'Integration step of the hold prediction, s (the simulator dt '
             'for an exact match)', positive, floating_point_range=(1e-6, 10.0)),
        Spec('imu_frame_id', 'body', 'frame_id expected on imu; empty accepts any', str,
             read_only=True),
        Spec('body_frame_id', 'body', 'frame_id of the published wrench', str, read_only=True),
    ]


class ControllerNode(Node):
    """Thin shell: Imu → τ_servo(ω) → WrenchStamped with the same stamp."""

    def __init__(self, **kwargs) -> None:
        super().__init__('msm_controller', **kwargs)
        self.params = ParameterSet(self, specs())
        self.rejected_frames = 0
        self._wrench = WrenchStamped()
        self._wrench.header.frame_id = self.params['body_frame_id']
        self.wrench_pub = self.create_publisher(WrenchStamped, 'wrench', RELIABLE)
        self.create_subscription(Imu, 'imu', self._on_imu, qos_profile_sensor_data)

    def _on_imu(self, msg: Imu) -> None:
        expected = self.params['imu_frame_id']
        if expected and msg.header.frame_id != expected:
            self.rejected_frames += 1
            self.get_logger().warn(f'imu rejected: frame_id {msg.header.frame_id!r}, '
                                   f'expected {expected!r}', throttle_duration_sec=5.0)
            return
        omega = from_vector3(msg.angular_velocity)
        p = self.params
        torque = metriplectic_torque(omega, p['inertia'], p['gain'])
        if p['energy_conserving_hold']:
            torque = energy_conserving_torque(p['inertia'].angular_momentum(omega), torque,
                                              p['inertia'], p['hold_period'], p['hold_step'])
        out = self._wrench
        out.header.stamp = msg.header.stamp
        to_vector3(torque, out.wrench.torque)
        self.wrench_pub.publish(out)


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    node = ControllerNode()
    executor = runtime.make_executor()
    executor.add_node(node)
    try:
        runtime.spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
