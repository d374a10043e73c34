# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The recording logic of ``msm_logger`` without ROS: what to record and what to do on failure.

:class:`Recorder` holds the decisions the node (:mod:`msm_ros.nodes.logger`) only executes:
topic selection as ``ros2 bag record``, the channels and the QoS to request, the per-topic
drains, the messages lost on the way (:class:`SequenceGaps`) and the stop on the first write
error. Details: docs/recording-analysis.md (Inside the bag package).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar

from msm_ros.bag.errors import BagWriteError, SchemaNotFoundError, TopicSkippedError
from msm_ros.bag.qos import QosOffer, adapted_request, offered_qos_yaml
from msm_ros.bag.writer import BagWriter
from msm_ros.units import NS_PER_S

__all__ = ['Recorder', 'TopicChannel', 'Derived', 'TakeHandle', 'SequenceGaps', 'open_writer',
           'is_hidden', 'message_type']

S = TypeVar('S')
M = TypeVar('M')
#: What loading a topic's message type may raise: no such package/module (ImportError), no
#: such message (AttributeError), a name not of the form pkg/msg/Type (ValueError).
_UNLOADABLE = (ImportError, AttributeError, ValueError, SchemaNotFoundError)


def open_writer(parameters: Mapping[str, Any]) -> BagWriter:
    """The writer the logger's parameters describe.

    The writer of the logger's parameters ``output``, ``compression``, ``chunk_size`` (bytes),
    ``split_size`` (bytes), ``split_duration`` (s; 0 never) and ``fsync``.

    Raises:
        BagWriteError: the output cannot be created.
    """
    return BagWriter(parameters['output'], compression=parameters['compression'],
                     chunk_size=parameters['chunk_size'], split_size=parameters['split_size'],
                     split_duration_ns=int(parameters['split_duration'] * NS_PER_S),
                     fsync=parameters['fsync'])


def is_hidden(topic: str) -> bool:
    """A hidden topic (``/_x``, ``/a/_b``): ``ros2 bag record --all`` leaves it out."""
    return any(part.startswith('_') for part in topic.split('/'))


class TakeHandle(Protocol):
    """A subscription handle that takes serialized messages.

    (``rclpy`` ``Subscription.handle``: held with ``with`` while taking; ``take_message(type,
    raw=True)`` gives the CDR bytes and the message info, times in ns, or None when nothing is
    queued).
    """

    def __enter__(self) -> object: ...

    def __exit__(self, *exc: object) -> object: ...

    def take_message(self, message_type: Any, raw: bool
                     ) -> tuple[bytes, Mapping[str, int]] | None:
        """Take one queued message: CDR bytes and message info, or None."""


def message_type(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type`` (imports ``pkg.msg``).

    Raises:
        ValueError: ``type_name`` is not of the form ``pkg/msg/Type``.
        ImportError, AttributeError: no such installed package or message.
    """
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class SequenceGaps:
    """Messages lost between the publishers and the recording.

    Counted from the gaps in their publication sequence numbers (rmw's per-publisher counter: +1 per
    message published; rclpy's MessageInfo ``publication_sequence_number``).

    rclpy hands no publisher id with a message, so each publisher's stream is followed as the
    one whose last number is the largest below the new one: exact for one publisher per
    topic, an estimate for several (it never counts a message that was received). What is
    lost before the first message received from a publisher is not seen, and a number of 0
    or None (an rmw that gives none) is ignored.
    """

    def __init__(self) -> None:
        self.dropped = 0
        self._last: list[int] = []  # the latest number of each publisher's stream

    def add(self, sequence: int | None) -> None:
        """One message received with publication sequence number ``sequence``."""
        if not sequence:
            return
        last = self._last
        if len(last) == 1 and last[0] < sequence:  # one publisher: the hot path
            self.dropped += sequence - last[0] - 1
            last[0] = sequence
            return
        below = [i for i, n in enumerate(last) if n < sequence]
        if not below:  # a publisher not seen yet (or restarted)
            last.append(sequence)
            return
        i = max(below, key=last.__getitem__)
        self.dropped += sequence - last[i] - 1
        last[i] = sequence


@dataclass(frozen=True)
class TopicChannel(Generic[M]):
    """A topic being recorded.

    Its message type, channel id and the QoS policies to request (rmw's names:
    ``reliable``/``best_effort``, ``volatile``/``transient_local``).
    """

    topic: str
    type_name: str
    message_type: M
    channel_id: int
    reliability: str
    durability: str

    def report(self) -> str:
        """``recording <topic> (<type>, <reliability>, <durability>)``."""
        return (f'recording {self.topic} ({self.type_name}, {self.reliability}, '
                f'{self.durability})')


@dataclass(frozen=True)
class Derived:
    """A topic written from each message of a recorded one (``/tf`` from ``pose``).

    ``convert`` turns the source's CDR bytes (of ``source_type``) into this topic's; ``schema``
    is the ros2msg text of ``type_name`` (which need not be installed), offered as ``offer``.
    """

    source_type: str
    topic: str
    type_name: str
    schema: str
    type_hash: str
    convert: Callable[[bytes], bytes]
    offer: QosOffer = field(default_factory=lambda: QosOffer(depth=100))  # tf2's broadcaster


def _write_derived(write: Callable[[int, bytes, int, int], None],
                   derived: tuple[int, Callable[[bytes], bytes]], data: bytes, log_time: int,
                   publish_time: int) -> None:
    """Write the derived message of ``data``; a source message it cannot convert gives none."""
    channel_id, convert = derived
    try:
        converted = convert(data)
    except ValueError:  # malformed bytes from the network: the source is recorded as it came
        return
    write(channel_id, converted, log_time, publish_time)


class Recorder(Generic[S]):
    """The logger's state.

    ``writer``, the wanted topics, what is recorded or skipped, the drains and the first write error
    (``failure``).

    Args:
        writer: the bag being written (its errors are :class:`BagWriteError`).
        topics: the resolved names to record; empty records every visible topic.
        derived: by resolved source topic, a topic to write from its messages.
    """

    def __init__(self, writer: BagWriter, topics: Iterable[str],
                 derived: Mapping[str, Derived] | None = None) -> None:
        self.writer = writer
        self.derived = dict(derived or {})
        #: by source topic: the derived channel's id and conversion, once its source is open
        self._derived_channels: dict[str, tuple[int, Callable[[bytes], bytes]]] = {}
        self.wanted = frozenset(topics)
        self.recording: dict[str, S] = {}
        self.skipped: set[str] = set()
        self.failure: BagWriteError | None = None
        self._drains: list[Callable[[], None]] = []
        #: the losses of each recorded topic (:class:`SequenceGaps`), by topic name
        self.gaps: dict[str, SequenceGaps] = {}

    def wants(self, topic: str) -> bool:
        """True if ``topic`` is to be subscribed now (wanted, not yet recorded nor skipped)."""
        if topic in self.recording or topic in self.skipped:
            return False
        return topic in self.wanted if self.wanted else not is_hidden(topic)

    def open_channel(self, topic: str, type_name: str, offers: Sequence[QosOffer], *,
                     type_hash: str, load: Callable[[str], M] = message_type
                     ) -> TopicChannel[M]:
        """Load ``type_name`` (``pkg/msg/Type``) and add its channel.

        Load ``type_name`` (``pkg/msg/Type``) with ``load`` (default :func:`message_type`) and add
        its channel, with the publishers' ``offers`` as ``offered_qos_profiles`` and ``type_hash``
        as ``topic_type_hash``.

        Raises:
            TopicSkippedError: the type or its schema is not installed; the topic is not
                considered again.
            BagWriteError: the bag cannot be written.
        """
        try:
            loaded = load(type_name)
            channel_id = self.writer.add_channel(topic, type_name,
                                                 offered_qos_yaml=offered_qos_yaml(offers),
                                                 type_hash=type_hash)
        except _UNLOADABLE as err:
            self.skipped.add(topic)
            raise TopicSkippedError(f'not recording {topic} ({type_name}): {err}') from err
        derived = self.derived.get(topic)
        if derived is not None and derived.source_type == type_name:
            self._derived_channels[topic] = (self.writer.add_channel(
                derived.topic, derived.type_name, schema=derived.schema,
                offered_qos_yaml=offered_qos_yaml([derived.offer]),
                type_hash=derived.type_hash), derived.convert)
        reliability, durability = adapted_request(offers)
        return TopicChannel(topic, type_name, loaded, channel_id, reliability, durability)

    def record(self, topic: str, subscription: S, drain: Callable[[], None]) -> None:
        """Record ``topic`` through ``subscription``; :meth:`drain` calls ``drain``."""
        self.recording[topic] = subscription
        self._drains.append(drain)

    def drainer(self, handle: TakeHandle, message_type: object, *, channel_id: int, limit: int,
                sim_now: Callable[[], int] | None = None, topic: str | None = None
                ) -> Callable[[], None]:
        """A drain: take and write up to ``limit`` queued messages from ``handle`` (the hot path).

        log_time is ``sim_now()`` (ns of the ROS clock, under ``use_sim_time``) or else rmw's
        received timestamp (the wall clock now if rmw gives none); publish_time is the source
        timestamp. With ``topic`` the messages lost before the take are counted in ``gaps[topic]``
        (:class:`SequenceGaps`).

        Raises (from the drain):
            BagWriteError: the bag cannot be written.
        """
        write = self.writer.write
        gaps = None if topic is None else self.gaps.setdefault(topic, SequenceGaps())
        seen = (lambda _: None) if gaps is None else gaps.add
        also = None if topic is None else self._derived_channels.get(topic)

        def drain() -> None:
            with handle:
                for _ in range(limit):  # bounded: a flood cannot starve the other topics
                    taken = handle.take_message(message_type, True)
                    if taken is None:
                        return
                    data, info = taken
                    seen(info.get('publication_sequence_number'))
                    received = (sim_now() if sim_now is not None
                                else info['received_timestamp'] or time.time_ns())
                    write(channel_id, data, received, info['source_timestamp'])
                    if also is not None:
                        _write_derived(write, also, data, received, info['source_timestamp'])
        return drain

    def drain(self) -> None:
        """Run every topic's drain, in the order they were added.

        Raises:
            BagWriteError: from a drain (a write failed); the drains after it do not run.
        """
        for drain in self._drains:
            drain()

    def flush(self) -> None:
        """Run every drain, then close the open chunk (:meth:`BagWriter.flush`).

        What was received so far survives a SIGKILL (and a power cut, with ``fsync``). Nothing once
        stopped.

        Raises:
            BagWriteError: a write failed.
        """
        if self.failure is None:
            self.drain()
            self.writer.flush()

    def stop(self, err: BagWriteError) -> list[S] | None:
        """Stop recording after ``err``.

        Forget the topics and drains and return the subscriptions to destroy; None if it had stopped
        already (report an error once).
        """
        if self.failure is not None:
            return None
        self.failure = err
        subscriptions = list(self.recording.values())
        self.recording.clear()
        self._drains.clear()
        return subscriptions

    def close(self) -> str | None:
        """Finalize the bag (:meth:`BagWriter.close`).

        The error text if that fails, for the shell to log as it shuts down (None if it closed
        cleanly).
        """
        try:
            self.writer.close()
        except BagWriteError as err:
            return str(err)
        return None

    @property
    def message_count(self) -> int:
        """Messages written so far, all topics."""
        return self.writer.message_count

    @property
    def dropped(self) -> int:
        """Messages lost before the drains took them so far, all topics (:class:`SequenceGaps`)."""
        return sum(gaps.dropped for gaps in self.gaps.values())

    def start_report(self) -> str:
        """``recording to <first file> (<topics>|all topics)``."""
        return (f'recording to {self.writer.paths[0]} ('
                + (', '.join(sorted(self.wanted)) or 'all topics') + ')')

    def end_report(self) -> str:
        """The end-of-recording report.

        ``wrote <n> messages to <files>``, and when messages were lost ``; dropped <d> before
        recording (<topic> <d>, ...)``.
        """
        text = f'wrote {self.message_count} messages to ' + ', '.join(map(str, self.writer.paths))
        if self.dropped:
            text += f'; dropped {self.dropped} before recording (' + ', '.join(
                f'{topic} {gaps.dropped}' for topic, gaps in sorted(self.gaps.items())
                if gaps.dropped) + ')'
        return text

    @staticmethod
    def failure_report(err: BagWriteError) -> str:
        """The one error line of a failed recording."""
        return f'{err}; recording stopped'
