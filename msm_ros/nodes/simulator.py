"""Node ``simulator``: the free rigid body under the torque it receives on ``wrench``.

Publishes ``imu`` (sensor_msgs/Imu: body angular velocity, rad/s, and the integrated
attitude of frame ``body_frame_id`` in the inertial frame) and ``/clock`` (the sim time).

``lockstep``: each control period it publishes ``imu`` stamped with the sim time and steps
only when the ``wrench`` carrying that stamp arrives (or, after ``lockstep_timeout`` s of
wall time, with zero torque, counted and logged). Until the first reply it re-sends the
first sample, so start-up order and DDS discovery do not matter.
``realtime``: a wall-clock timer at ``control_period / real_time_factor`` steps with the
latest torque held.
"""

from __future__ import annotations

import json
import time

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu

from msm_ros.canonical import CanonicalPlant
from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import from_vector3, stamp_from_ns, stamp_to_ns, to_vector3
from msm_ros.nodes.parameters import (ParameterSet, Spec, non_negative, one_of, positive,
                                      vector3)
from msm_ros.plant import RigidBodyPlant
from msm_ros.rigid_body import InertiaTensor
from msm_ros.summary import RunSummary, summarize

__all__ = ['SimulatorNode', 'main', 'RELIABLE']

#: QoS of the lockstep topics: reliable, keep last 10, volatile.
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
_NS = 1_000_000_000
_HANDSHAKE_PERIOD = 0.1  # s of wall time between re-sends of the first sample


def _seconds_to_ns(seconds: float) -> int:
    return int(round(seconds * _NS))


def specs() -> list[Spec]:
    return [
        Spec('inertia', [10.0, 5.0, 1.0],
             'Inertia tensor σ, kg·m²: 3 principal moments or 9 entries (row-major, symmetric '
             'positive definite) in the body frame', InertiaTensor.from_values, read_only=True),
        Spec('initial_angular_momentum', [1.0, 0.1, 0.1],
             'L(0) in the body frame, N·m·s', vector3, read_only=True),
        Spec('mode', 'lockstep', 'lockstep (wait for the wrench of each sample) or realtime '
             '(wall-clock paced, torque held from the latest wrench)',
             one_of('lockstep', 'realtime'), read_only=True, constraints='lockstep | realtime'),
        Spec('model', 'reduced', 'reduced (L, eq. MPdotL) or canonical (Euler angles and '
             'conjugate momenta (χ, p), eq022; msm_ros.canonical)',
             one_of('reduced', 'canonical'), read_only=True, constraints='reduced | canonical'),
        Spec('dt', 0.1, 'Integration step bound, s (Gauss–Legendre order 4)', positive,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('control_period', 0.1, 'Sample and zero-order-hold period, s', positive,
             read_only=True, floating_point_range=(1e-6, 10.0)),
        Spec('duration', 0.0, 'Sim time to run, s; 0 runs forever', non_negative,
             read_only=True),
        Spec('real_time_factor', 1.0, 'realtime mode: sim seconds per wall second', positive,
             floating_point_range=(1e-3, 1e3)),
        Spec('lockstep_timeout', 1.0, 'lockstep: wall seconds to wait for a wrench before '
             'stepping with zero torque', positive, floating_point_range=(1e-3, 60.0)),
        Spec('body_frame_id', 'body', 'frame_id of imu, and the only one accepted on wrench',
             str, read_only=True),
    ]


class SimulatorNode(Node):
    """The simulated body; :attr:`finished` completes when ``duration`` is reached.

    ``log_summary=False`` leaves the end-of-run summary to the caller (msm_graph prints one).
    """

    def __init__(self, *, log_summary: bool = True, **kwargs) -> None:
        super().__init__('simulator', **kwargs)
        self._log_summary = log_summary
        self.params = ParameterSet(self, specs(), on_change=self._on_parameters)
        p = self.params
        plant = CanonicalPlant if p['model'] == 'canonical' else RigidBodyPlant
        self.plant = plant(p['inertia'], np.array(p['initial_angular_momentum']), p['dt'])
        self.period_ns = _seconds_to_ns(p['control_period'])
        self.end_ns = _seconds_to_ns(p['duration'])
        self.frame_id = p['body_frame_id']
        self.sim_ns = 0
        self.torque = np.zeros(3)
        self.missed_replies = 0
        self.rejected_frames = 0
        self.stale_replies = 0
        self.steps = 0
        self.finished = Future()
        self._waiting = True  # lockstep: a sample is out and its wrench has not come back
        self._sent_at = 0.0
        self._last_wait_log = time.monotonic()

        self._imu = Imu()
        self._imu.header.frame_id = self.frame_id
        # REP-145 / Imu.msg: no linear acceleration is produced (element 0 = -1); orientation
        # and angular velocity are exact, their covariance left zero.
        self._imu.linear_acceleration_covariance[0] = -1.0
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, RELIABLE)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._lockstep = p['mode'] == 'lockstep'
        if self._lockstep:
            self.pacing_timer = self.create_timer(self._lockstep_poll(), self._check_lockstep,
                                            clock=steady)
        else:
            self.pacing_timer = self.create_timer(self._tick_period(), self._tick, clock=steady)
        self._publish_state()

    def _lockstep_poll(self) -> float:
        return min(_HANDSHAKE_PERIOD, self.params['lockstep_timeout'] / 4.0)

    def _tick_period(self) -> float:
        return self.params['control_period'] / self.params['real_time_factor']

    def _on_parameters(self, changed: set[str]) -> None:
        period = self._lockstep_poll() if self._lockstep else self._tick_period()
        self.pacing_timer.timer_period_ns = _seconds_to_ns(period)

    # -- publishing -------------------------------------------------------------------
    def _publish_state(self) -> None:
        stamp = stamp_from_ns(self.sim_ns)
        self.clock_pub.publish(ClockMsg(clock=stamp))
        msg = self._imu
        msg.header.stamp = stamp
        x, y, z, w = self.plant.attitude.as_quat()
        q = msg.orientation
        q.x, q.y, q.z, q.w = float(x), float(y), float(z), float(w)
        to_vector3(self.plant.angular_velocity, msg.angular_velocity)
        self.imu_pub.publish(msg)
        self._sent_at = time.monotonic()
        self._waiting = True

    def _step(self, torque: np.ndarray) -> None:
        self.torque = torque
        self.plant.advance(torque, self.period_ns / _NS)
        self.sim_ns += self.period_ns
        self.steps += 1
        self._publish_state()
        if self.end_ns and self.sim_ns >= self.end_ns:
            self._finish()

    def _finish(self) -> None:
        self._waiting = False
        for timer in list(self.timers):
            timer.cancel()
        summary = self.summary()
        if self._log_summary:
            self.get_logger().info(f'reached duration {self.sim_ns / _NS:.3f} s\n'
                                   f'{summary.format()}')
            self.get_logger().info('summary: ' + json.dumps(self.report(summary)))
        if not self.finished.done():
            self.finished.set_result(summary)

    def summary(self, gain: float | None = None) -> RunSummary:
        return summarize(self.plant, gain, time=self.sim_ns / _NS)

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
        torque = from_vector3(msg.wrench.torque)
        if not np.all(np.isfinite(torque)):
            self.get_logger().warn('wrench rejected: non-finite torque',
                                   throttle_duration_sec=5.0)
            return
        if not self._lockstep:
            self.torque = torque
            return
        if not self._waiting or stamp_to_ns(msg.header.stamp) != self.sim_ns:
            self.stale_replies += 1
            return
        self._step(torque)

    def _check_lockstep(self) -> None:
        if not self._waiting:
            return
        waited = time.monotonic() - self._sent_at
        if self.steps == 0:  # handshake: re-send the first sample until a controller answers
            if time.monotonic() - self._last_wait_log > 5.0:
                self._last_wait_log = time.monotonic()
                self.get_logger().info('waiting for a controller to answer on wrench')
            self._publish_state()
        elif waited > self.params['lockstep_timeout']:
            self.missed_replies += 1
            self.get_logger().warn(
                f'no wrench for t = {self.sim_ns / _NS:.3f} s within '
                f'{self.params["lockstep_timeout"]} s; stepping with zero torque '
                f'({self.missed_replies} missed)', throttle_duration_sec=5.0)
            self._step(np.zeros(3))

    def _tick(self) -> None:
        self._step(self.torque)


def main(args: list[str] | None = None) -> None:
    runtime.init(args)
    node = SimulatorNode()
    executor = runtime.make_executor()
    executor.add_node(node)
    try:
        runtime.spin(executor, node.finished)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
