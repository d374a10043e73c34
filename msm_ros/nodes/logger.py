"""Node ``mcap_logger`` (executable ``msm_logger``): record topics to MCAP as rosbag2 does.

Subscriptions are raw (``raw=True``): the serialized CDR bytes go straight into the file,
with log_time = the receive time (rmw's received timestamp; the node clock at the take
under ``use_sim_time``) and publish_time = the publisher's source timestamp.

No executor dispatches the subscriptions: they belong to a companion node that is never
spun (``<name>_reader``), and a steady timer of the logger takes everything queued every
``drain_period`` s. A recording then costs one take and one write per message instead of
an executor wake-up each, the take hands over the MessageInfo under any executor (the
EventsExecutor cannot), and a process that also runs the MSM loop (``msm_graph``) is not
woken per logged message. Topics are discovered every ``discovery_period`` s, so an
empty ``topics`` records every topic that has a publisher, including ones that appear later.
Each subscription requests what every publisher offers (rosbag2's adapted QoS), and the
publishers' QoS goes into the channel metadata. The file layout, splitting and error
behaviour are :class:`msm_ros.bag.writer.BagWriter`'s. SIGINT/SIGTERM end the spin
(:mod:`msm_ros.nodes.runtime`) and the file is finalized with every message taken.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.task import Future

from msm_ros.bag.errors import BagWriteError, SchemaNotFoundError
from msm_ros.bag.qos import QosOffer, adapted_request, offered_qos_yaml
from msm_ros.bag.writer import BagWriter
from msm_ros.nodes import runtime
from msm_ros.nodes.parameters import ParameterSet
from msm_ros.servo.parameters import logger_specs

__all__ = ['LoggerNode', 'main', 'qos_offer']

def qos_offer(profile: QoSProfile) -> QosOffer:
    """The rclpy QoS profile of a publisher as :class:`~msm_ros.bag.qos.QosOffer`."""
    return QosOffer(
        history=profile.history.name.lower(), depth=int(profile.depth),
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=profile.deadline.nanoseconds, lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def _undispatched(_message) -> None:
    """The reader node is never spun: its subscriptions are drained by the logger."""
    raise RuntimeError('the logger reader node must not be added to an executor')


def _message_class(type_name: str):
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class LoggerNode(Node):
    """Records to :attr:`writer`; :attr:`failed` completes if the file cannot be written.

    Raises:
        BagWriteError: at construction, when the output cannot be created.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__('mcap_logger', **kwargs)
        self.params = p = ParameterSet(self, logger_specs())
        self.writer = BagWriter(p['output'], compression=p['compression'],
                                chunk_size=p['chunk_size'], split_size=p['split_size'],
                                split_duration_ns=int(p['split_duration'] * 1e9))
        self.failed = Future()
        self._wanted = {self.resolve_topic_name(name) for name in p['topics']}
        self._recording: dict[str, Subscription] = {}
        self._drains: list[Callable[[], None]] = []
        self._skipped: set[str] = set()
        self._sim_time = self.get_parameter('use_sim_time').value
        # Topic names are resolved here already, hence no global remapping in the reader.
        self._reader = Node(f'{self.get_name()}_reader', namespace=self.get_namespace(),
                            context=self.context, use_global_arguments=False,
                            start_parameter_services=False, enable_rosout=False)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(p['discovery_period'], self.discover, clock=steady)
        self._drain_timer = self.create_timer(p['drain_period'], self.drain, clock=steady)
        self.discover()
        self.get_logger().info(f'recording to {self.writer.paths[0]} ('
                               + (', '.join(sorted(self._wanted)) or 'all topics') + ')')

    def discover(self) -> None:
        """Subscribe to every wanted topic that has appeared since the last pass."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recording or topic in self._skipped:
                continue
            if self._wanted and topic not in self._wanted:
                continue
            if not self._wanted and any(part.startswith('_') for part in topic.split('/')):
                continue  # hidden topics, as ros2 bag record --all
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, types[0], publishers)

    def _subscribe(self, topic: str, type_name: str, publishers) -> None:
        offers = [qos_offer(info.qos_profile) for info in publishers]
        try:
            msg_class = _message_class(type_name)
            channel = self.writer.add_channel(topic, type_name, offered_qos_yaml(offers),
                                              str(publishers[0].topic_type_hash))
        except (ImportError, AttributeError, ValueError, SchemaNotFoundError) as err:
            self._skipped.add(topic)
            self.get_logger().warn(f'not recording {topic} ({type_name}): {err}')
            return
        except BagWriteError as err:
            self._fail(err)
            return
        reliability, durability = adapted_request(offers)
        qos = QoSProfile(depth=self.params['queue_depth'],
                         reliability=ReliabilityPolicy[reliability.upper()],
                         durability=DurabilityPolicy[durability.upper()])
        subscription = self._reader.create_subscription(msg_class, topic, _undispatched, qos,
                                                        raw=True)
        self._recording[topic] = subscription
        self._drains.append(self._drainer(subscription, channel, qos.depth))
        self.get_logger().info(f'recording {topic} ({type_name}, {reliability}, {durability})')

    def _drainer(self, subscription: Subscription, channel: int, limit: int
                 ) -> Callable[[], None]:
        """Take and write up to ``limit`` queued messages of ``subscription`` (the hot path)."""
        handle, msg_class, write = subscription.handle, subscription.msg_type, self.writer.write
        clock, sim_time = self.get_clock(), self._sim_time

        def drain() -> None:
            with handle:
                for _ in range(limit):  # bounded: a flood cannot starve the other topics
                    taken = handle.take_message(msg_class, True)
                    if taken is None:
                        return
                    data, info = taken
                    received = (clock.now().nanoseconds if sim_time
                                else info['received_timestamp'] or time.time_ns())
                    write(channel, data, received, info['source_timestamp'])
        return drain

    def drain(self) -> None:
        """Write every message queued on the recorded topics."""
        try:
            for drain in self._drains:
                drain()
        except BagWriteError as err:
            self._fail(err)

    def _fail(self, err: BagWriteError) -> None:
        """One clear error, then stop recording; what is on disk stays readable."""
        if self.failed.done():
            return
        self.get_logger().error(f'{err}; recording stopped')
        self._timer.cancel()
        self._drain_timer.cancel()
        for subscription in self._recording.values():
            self._reader.destroy_subscription(subscription)
        self._recording.clear()
        self._drains.clear()
        self.failed.set_result(err)

    def hears(self, *topics: str) -> bool:
        """True once each topic is subscribed and matched with a publisher."""
        subs = [self._recording.get(topic) for topic in topics]
        return all(sub is not None and sub.get_publisher_count() > 0 for sub in subs)

    @property
    def message_count(self) -> int:
        return self.writer.message_count

    def destroy_node(self) -> None:
        """Take what is queued, finalize the bag (summary, indexes, metadata.yaml), go."""
        if self.context.ok():
            self.drain()
        self._reader.destroy_node()
        try:
            self.writer.close()
        except BagWriteError as err:
            self.get_logger().error(str(err))
        self.get_logger().info(f'wrote {self.message_count} messages to '
                               + ', '.join(map(str, self.writer.paths)))
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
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
