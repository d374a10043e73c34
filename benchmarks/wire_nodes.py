"""The lockstep loop's per-step work on the wire path, for measurement only.

A copy of what ``msm_simulator`` and ``msm_controller`` do per step in their default
configuration (lockstep, exact gyro, ideal actuator, identity mounting, no filter or
limits), with the messages taken raw (``raw=True``) and published as serialized bytes
through :mod:`msm_ros.nodes.wire` instead of Imu / WrenchStamped objects. The nodes
themselves are not changed here; this copy shows what the wire path buys
(benchmarks/pingpong.py, benchmarks/latency.py) and goes once the nodes use the codec.

Per step, as the nodes: the simulator checks the wrench's frame, finiteness and stamp,
advances the plant (:class:`~msm_ros.physics.plant.RigidBodyPlant`, GL2, the torque held
over the control period), publishes ``/clock`` if anyone listens and the Imu (ω = σ⁻¹L,
the plant's quaternion); the controller runs the sample guard and the watchdog, the torque
law (eq. tau.servo.L, :func:`~msm_ros.physics.metriplectic.metriplectic_torque_floats`),
publishes the wrench and books the sample's latency in the diagnostics window.

    python benchmarks/wire_nodes.py --role controller   # a wire-path msm_controller
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu

from msm_ros.nodes.simulator import RELIABLE
from msm_ros.nodes.wire import ImuDecoder, ImuEncoder, WrenchDecoder, WrenchEncoder, encode_clock
from msm_ros.physics.metriplectic import metriplectic_torque_floats
from msm_ros.physics.plant import RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.diagnostics import InputWindow
from msm_ros.servo.input_guard import SampleGuard, Watchdog, WatchdogState
from msm_ros.units import NS_PER_S, seconds_to_ns

_INERTIA = (10.0, 5.0, 1.0)  # the defaults of config/msm.yaml and of both nodes
_MOMENTUM = (1.0, 0.1, 0.1)
_GAIN = 0.1
_NO_ACCELERATION = (-1.0,) + (0.0,) * 8  # REP-145: linear acceleration not reported


class WireSimulator(Node):
    """Lockstep simulator of ``duration`` s (control period = dt = ``period``) on raw bytes."""

    def __init__(self, duration: float, *, period: float = 0.1, frame_id: str = 'body') -> None:
        super().__init__('simulator')
        self.plant = RigidBodyPlant(InertiaTensor.from_values(_INERTIA), np.array(_MOMENTUM),
                                    period)
        self.period, self.period_ns = period, seconds_to_ns(period)
        self.end_ns = seconds_to_ns(duration)
        self.frame_id = frame_id
        self.sim_ns = self.steps = self.missed_replies = self.stale_replies = 0
        self.finished = Future()
        self._waiting = True
        self._imu = ImuEncoder(frame_id, linear_acceleration_covariance=_NO_ACCELERATION)
        self._wrench = WrenchDecoder()
        self._sample = b''
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, RELIABLE, raw=True)
        self._handshake = self.create_timer(0.1, self._resend,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._publish_state()

    def _publish_state(self) -> None:
        if self.clock_pub.get_subscription_count():
            self.clock_pub.publish(encode_clock(self.sim_ns))
        plant = self.plant
        omega = plant.inertia.angular_velocity_floats(plant.momentum.tolist())
        self._sample = self._imu.encode(self.sim_ns, plant.quaternion, omega)
        self.imu_pub.publish(self._sample)
        self._waiting = True

    def _resend(self) -> None:
        if self.steps == 0:  # the handshake: the first sample until a controller answers
            self.imu_pub.publish(self._sample)

    def _on_wrench(self, raw: bytes) -> None:
        stamp, frame, tx, ty, tz = self._wrench.decode(raw)
        if frame != self.frame_id or not (math.isfinite(tx) and math.isfinite(ty)
                                          and math.isfinite(tz)):
            return
        if not self._waiting or stamp != self.sim_ns:
            self.stale_replies += 1
            return
        self.plant.advance((tx, ty, tz), self.period)
        self.sim_ns += self.period_ns
        self.steps += 1
        self._publish_state()
        if self.end_ns and self.sim_ns >= self.end_ns:
            self._waiting = False
            self._handshake.cancel()
            if not self.finished.done():
                self.finished.set_result(self.steps)


class WireController(Node):
    """msm_controller's default per-sample path on raw bytes: guard → τ_servo → wrench."""

    def __init__(self, *, frame_id: str = 'body') -> None:
        super().__init__('msm_controller')
        self.inertia = InertiaTensor.from_values(_INERTIA)
        self.guard = SampleGuard(frame_id, 100.0)
        self.watchdog = Watchdog(0.5)
        self.window = InputWindow()
        self._answered: tuple[int, float, float, float] | None = None
        self._last = b''
        self._imu = ImuDecoder()
        self._wrench = WrenchEncoder(frame_id)
        self._clock = self.get_clock()
        self.wrench_pub = self.create_publisher(WrenchStamped, 'wrench', RELIABLE)
        self.create_subscription(Imu, 'imu', self._on_imu, qos_profile_sensor_data, raw=True)

    def _on_imu(self, raw: bytes) -> None:
        stamp, frame, x, y, z = self._imu.decode(raw)
        if self.watchdog.state is not WatchdogState.ACTIVE:
            self.guard.restart()
            self._answered = None
        if self.guard.check(stamp, frame, x, y, z) is not None:
            if self._answered == (stamp, x, y, z):  # the simulator's handshake re-send
                self.wrench_pub.publish(self._last)
            return
        self._answered = (stamp, x, y, z)
        self.watchdog.feed(time.monotonic())
        self._last = self._wrench.encode(stamp, *metriplectic_torque_floats((x, y, z),
                                                                           self.inertia, _GAIN))
        self.wrench_pub.publish(self._last)
        clock = self._clock
        now = clock.now().nanoseconds if clock.ros_time_is_active else time.time_ns()
        self.window.add((now - stamp) / NS_PER_S, False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--role', choices=('controller',), required=True)
    parser.parse_args()
    import harness
    from msm_ros.nodes import runtime
    harness.isolate_dds()
    runtime.init()
    harness.serve(WireController())


if __name__ == '__main__':
    main()
