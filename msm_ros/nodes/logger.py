# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Node ``mcap_logger`` (executable ``msm_logger``): record topics to MCAP as rosbag2 does.

Raw subscriptions of a companion node that is never spun (``<name>_reader``), drained by a
steady timer every ``drain_period`` s, so the serialized bytes go straight into the file without
an executor wake-up per message; topics are discovered every ``discovery_period`` s. The
decisions are :class:`~msm_ros.bag.recorder.Recorder`'s, the files
:class:`~msm_ros.bag.writer.BagWriter`'s; drops go to ``/diagnostics`` every
:data:`DIAGNOSTICS_PERIOD` s. Details: docs/recording-analysis.md (How it keeps up).
"""

from __future__ import annotations

import sys
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.task import Future

from msm_ros.bag.errors import BagWriteError, TopicSkippedError
from msm_ros.bag.parameters import logger_specs
from msm_ros.bag.qos import qos_offer
from msm_ros.bag.recorder import Derived, Recorder, open_writer
from msm_ros.nodes import runtime
from msm_ros.nodes.conversions import diagnostic_array
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.view.tf import POSE_TYPE, TF_TOPIC, TF_TYPE, TF_TYPE_HASH, PoseToTf, tf_schema

__all__ = ['LoggerNode', 'main', 'qos_offer', 'DIAGNOSTICS_PERIOD']

#: Wall seconds between two ``/diagnostics`` reports of the logger.
DIAGNOSTICS_PERIOD = 1.0


def _undispatched(_message: object) -> None:
    """The reader node is never spun: its subscriptions are drained by the logger."""
    raise RuntimeError('the logger reader node must not be added to an executor')


class LoggerNode(Node):
    """Records to :attr:`writer`; :attr:`failed` completes if the file cannot be written.

    Raises :class:`BagWriteError` at construction when the output cannot be created.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('mcap_logger', **kwargs)
        self.params = p = ParameterSet(self, logger_specs())
        self.writer = open_writer(p)
        derived = {} if not p['tf_from_pose'] else {self.resolve_topic_name(p['tf_from_pose']):
                   Derived(POSE_TYPE, TF_TOPIC, TF_TYPE, tf_schema(), TF_TYPE_HASH,
                           PoseToTf(p['tf_child_frame_id']))}
        self.recorder: Recorder[Subscription] = Recorder(
            self.writer, (self.resolve_topic_name(name) for name in p['topics']), derived)
        self.failed = Future()
        clock = self.get_clock()
        self._sim_now = ((lambda: clock.now().nanoseconds)
                         if self.get_parameter('use_sim_time').value else None)
        # Topic names are resolved here already, hence no global remapping in the reader.
        self._reader = Node(f'{self.get_name()}_reader', namespace=self.get_namespace(),
                            context=self.context, use_global_arguments=False,
                            start_parameter_services=False, enable_rosout=False)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(p['discovery_period'], self.discover, clock=steady)
        self._drain_timer = self.create_timer(p['drain_period'], self.drain, clock=steady)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._reported_drops = 0
        self._timers = [self._timer, self._drain_timer, self.create_timer(
            DIAGNOSTICS_PERIOD, self.publish_diagnostics, clock=steady)]
        if p['flush_period'] > 0:
            self._timers.append(self.create_timer(p['flush_period'], self.flush,
                                                  clock=steady))
        self.discover()
        self.get_logger().info(self.recorder.start_report())

    def discover(self) -> None:
        """Subscribe to every wanted topic that has appeared since the last pass."""
        for topic, types in self.get_topic_names_and_types():
            if self.recorder.wants(topic):
                publishers = self.get_publishers_info_by_topic(topic)
                if publishers:
                    self._subscribe(topic, types[0], publishers)

    def _subscribe(self, topic: str, type_name: str, publishers: list[Any]) -> None:
        try:
            channel = self.recorder.open_channel(
                topic, type_name, [qos_offer(info.qos_profile) for info in publishers],
                type_hash=str(publishers[0].topic_type_hash))
        except TopicSkippedError as err:
            self.get_logger().warning(str(err))
            return
        except BagWriteError as err:
            self._fail(err)
            return
        qos = QoSProfile(depth=self.params['queue_depth'],
                         reliability=ReliabilityPolicy[channel.reliability.upper()],
                         durability=DurabilityPolicy[channel.durability.upper()])
        subscription = self._reader.create_subscription(channel.message_type, topic,
                                                        _undispatched, qos, raw=True)
        self.recorder.record(topic, subscription, self.recorder.drainer(
            subscription.handle, subscription.msg_type, channel_id=channel.channel_id,
            limit=qos.depth, sim_now=self._sim_now, topic=topic))
        self.get_logger().info(channel.report())

    def drain(self) -> None:
        """Write every message queued on the recorded topics."""
        try:
            self.recorder.drain()
        except BagWriteError as err:
            self._fail(err)

    def flush(self) -> None:
        """Write everything queued and close the open chunk."""
        try:
            self.recorder.flush()
        except BagWriteError as err:
            self._fail(err)

    def _fail(self, err: BagWriteError) -> None:
        """One clear error, then stop recording; what is on disk stays readable."""
        subscriptions = self.recorder.stop(err)
        if subscriptions is None:
            return
        self.get_logger().error(self.recorder.failure_report(err))
        for timer in self._timers:
            timer.cancel()
        for subscription in subscriptions:
            self._reader.destroy_subscription(subscription)
        self.failed.set_result(err)

    def publish_diagnostics(self) -> None:
        """Publish the logger's ``/diagnostics`` report.

        Messages written and dropped (in all and per topic); WARN when messages were dropped since
        the last report.
        """
        recorder = self.recorder
        dropped = recorder.dropped
        new = dropped - self._reported_drops
        self._reported_drops = dropped
        message = (f'{new} messages dropped before recording (the logger does not keep up)'
                   if new else 'ok')
        values = [('messages written', str(recorder.message_count)),
                  ('messages dropped', str(dropped)),
                  *((f'dropped {topic}', str(gaps.dropped))
                    for topic, gaps in sorted(recorder.gaps.items()))]
        self.diagnostics_pub.publish(diagnostic_array(
            f'{self.get_name()}: recording', 1 if new else 0, message, values,
            hardware_id=str(recorder.writer.paths[0]), stamp=self.get_clock().now().to_msg()))

    def hears(self, *topics: str) -> bool:
        """True once each topic is subscribed and matched with a publisher."""
        subs = [self.recorder.recording.get(topic) for topic in topics]
        return all(sub is not None and sub.get_publisher_count() > 0 for sub in subs)

    @property
    def message_count(self) -> int:
        """The number of messages written."""
        return self.recorder.message_count

    def destroy_node(self) -> None:
        """Take what is queued, finalize the bag (summary, indexes, metadata.yaml), go."""
        if self.context.ok():
            self.drain()
        self._reader.destroy_node()
        error = self.recorder.close()
        if error is not None:
            self.get_logger().error(error)
        self.get_logger().info(self.recorder.end_report())
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the ``msm_logger`` executable; returns the exit status."""
    runtime.init(args)
    try:
        node = LoggerNode()
    except BagWriteError as err:
        print(f'msm_logger: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    runtime.run(node, node.failed)
    return 1 if node.failed.done() else 0


if __name__ == '__main__':
    sys.exit(main())
