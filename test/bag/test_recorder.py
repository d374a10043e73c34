# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The logger's recording logic without ROS: topic choice, channels, drains, the first failure."""

from __future__ import annotations

import enum
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from mcap.reader import make_reader

from msm_ros.bag.errors import BagWriteError, TopicSkippedError
from msm_ros.bag.qos import INFINITE_NS, QosOffer, qos_offer
from msm_ros.bag.recorder import Recorder, is_hidden, message_type, open_writer
from msm_ros.bag.recover import recover
from msm_ros.bag.writer import BagWriter
from support.bags import FakeHandle

IMU = 'sensor_msgs/msg/Imu'


def _messages(path: Path) -> list[tuple[str, bytes, int, int]]:
    with open(path, 'rb') as f:
        return [(channel.topic, message.data, message.log_time, message.publish_time)
                for _, channel, message in make_reader(f).iter_messages()]


def _channels(path: Path) -> dict[str, dict[str, str]]:
    with open(path, 'rb') as f:
        return {c.topic: c.metadata for c in make_reader(f).get_summary().channels.values()}


def _recorder(tmp_path: Path, topics=()) -> Recorder[str]:
    return Recorder(BagWriter(tmp_path / 'rec.mcap'), topics)


def test_no_topic_list_wants_every_visible_topic_till_recorded(tmp_path):
    recorder = _recorder(tmp_path)
    assert recorder.wants('/imu') and recorder.wants('/ns/wrench')
    assert not recorder.wants('/_hidden') and not recorder.wants('/ns/_private/x')
    recorder.record('/imu', 'subscription', lambda: None)
    assert not recorder.wants('/imu')
    assert recorder.recording == {'/imu': 'subscription'}


def test_topic_list_selects_exactly_those_hidden_included(tmp_path):
    recorder = _recorder(tmp_path, ['/imu', '/_internal'])
    assert recorder.wants('/imu') and recorder.wants('/_internal')
    assert not recorder.wants('/wrench')
    assert is_hidden('/a/_b') and not is_hidden('/a/b_')


def test_channel_metadata_holds_offers_and_the_common_request(tmp_path):
    recorder = _recorder(tmp_path)
    offers = [QosOffer(durability='transient_local'),
              QosOffer(reliability='best_effort', durability='transient_local')]
    channel = recorder.open_channel('/imu', IMU, offers, type_hash='RIHS01_ab',
                                    load=lambda name: f'class of {name}')
    assert (channel.reliability, channel.durability) == ('best_effort', 'transient_local')
    assert channel.message_type == f'class of {IMU}'
    assert channel.report() == f'recording /imu ({IMU}, best_effort, transient_local)'
    assert recorder.close() is None
    metadata = _channels(tmp_path / 'rec.mcap')['/imu']
    assert metadata['topic_type_hash'] == 'RIHS01_ab'
    profiles = yaml.safe_load(metadata['offered_qos_profiles'])
    assert [p['reliability'] for p in profiles] == ['reliable', 'best_effort']


@pytest.mark.parametrize('type_name, load, cause', [
    ('no_such_pkg/msg/Thing', message_type, 'no_such_pkg'),          # ImportError
    ('std_msgs/msg/NoSuchMessage', message_type, 'NoSuchMessage'),   # AttributeError
    ('not_a_type_name', message_type, 'unpack'),                     # ValueError
    ('no_such_pkg/msg/Thing', lambda name: object, 'no_such_pkg'),   # SchemaNotFoundError
])
def test_topic_of_unloadable_type_is_skipped_for_good_by_name(tmp_path, type_name, load, cause):
    recorder = _recorder(tmp_path)
    with pytest.raises(TopicSkippedError, match=f'not recording /odd \\({type_name}\\)') as err:
        recorder.open_channel('/odd', type_name, [QosOffer()], type_hash='', load=load)
    assert cause in str(err.value)
    assert not recorder.wants('/odd') and recorder.wants('/imu')


def test_message_type_loads_the_installed_class():
    from sensor_msgs.msg import Imu
    assert message_type(IMU) is Imu


def test_drain_takes_at_most_limit_per_pass_with_rosbag2_times(tmp_path):
    recorder = _recorder(tmp_path)
    channel = recorder.open_channel('/imu', IMU, [QosOffer()], type_hash='', load=str)
    handle = FakeHandle(*[(bytes([i]), {'received_timestamp': 1000 + i,
                                        'source_timestamp': 500 + i}) for i in range(5)],
                        (b'late', {'received_timestamp': 0, 'source_timestamp': 7}))
    drain = recorder.drainer(handle, 'Imu class', channel_id=channel.channel_id, limit=2)
    recorder.record('/imu', 'subscription', drain)
    recorder.drain()
    assert recorder.message_count == 2 and handle.held == 1
    before = time.time_ns()
    recorder.drain()
    recorder.drain()
    recorder.drain()  # the last pass finds the queue empty
    after = time.time_ns()
    assert handle.taken_types == ['Imu class'] * 7
    assert recorder.end_report() == f'wrote 6 messages to {tmp_path / "rec.mcap"}'
    recorder.close()
    messages = _messages(tmp_path / 'rec.mcap')
    assert [m[1:] for m in messages[:5]] == [(bytes([i]), 1000 + i, 500 + i) for i in range(5)]
    # rmw gave no receipt time: the wall clock at the take
    assert messages[5][1] == b'late' and before <= messages[5][2] <= after
    assert messages[5][3] == 7


def test_under_sim_time_log_time_is_the_ros_clock_at_take(tmp_path):
    recorder = _recorder(tmp_path)
    channel = recorder.open_channel('/imu', IMU, [QosOffer()], type_hash='', load=str)
    handle = FakeHandle((b'a', {'received_timestamp': 1000, 'source_timestamp': 5}),
                        (b'b', {'received_timestamp': 2000, 'source_timestamp': 6}))
    sim_clock = iter([3_000_000_000, 4_000_000_000])
    recorder.drainer(handle, IMU, channel_id=channel.channel_id, limit=10,
                     sim_now=lambda: next(sim_clock))()
    recorder.close()
    assert [m[2:] for m in _messages(tmp_path / 'rec.mcap')] == [
        (3_000_000_000, 5), (4_000_000_000, 6)]


def test_the_first_write_error_stops_every_drain_once(tmp_path):
    recorder = _recorder(tmp_path)
    calls: list[str] = []
    error = BagWriteError('cannot write bag file x: No space left on device')

    def failing() -> None:
        calls.append('failing')
        raise error

    recorder.record('/a', 'sub a', failing)
    recorder.record('/b', 'sub b', lambda: calls.append('b'))
    with pytest.raises(BagWriteError):
        recorder.drain()
    assert calls == ['failing']  # the drains after a failed one do not run
    assert recorder.stop(error) == ['sub a', 'sub b']
    assert recorder.failure is error and recorder.recording == {}
    assert recorder.stop(error) is None  # reported once
    recorder.drain()
    assert calls == ['failing']
    assert recorder.failure_report(error) == f'{error}; recording stopped'


def test_start_report_names_file_and_sorted_topics_or_all(tmp_path):
    listed = Recorder(BagWriter(tmp_path / 'a.mcap'), ['/wrench', '/imu'])
    everything = Recorder(BagWriter(tmp_path / 'b.mcap'), [])
    assert listed.start_report() == f'recording to {tmp_path / "a.mcap"} (/imu, /wrench)'
    assert everything.start_report() == f'recording to {tmp_path / "b.mcap"} (all topics)'


def test_open_writer_converts_the_split_duration_from_seconds(tmp_path):
    writer = open_writer({'output': str(tmp_path / 'split.mcap'), 'compression': 'lz4',
                          'chunk_size': 4096, 'split_size': 0, 'split_duration': 1.5,
                          'fsync': False})
    channel = writer.add_channel('/imu', IMU)
    for log_time in (0, 1_499_999_999, 1_500_000_000, 2_000_000_000):
        writer.write(channel, b'x', log_time, log_time)
    writer.close()
    assert [p.name for p in writer.paths] == ['split_0.mcap', 'split_1.mcap']
    assert [m[2] for m in _messages(writer.paths[1])] == [1_500_000_000, 2_000_000_000]


class _Policy(enum.Enum):
    KEEP_LAST = 1
    BEST_EFFORT = 2
    TRANSIENT_LOCAL = 3
    AUTOMATIC = 4


def test_qos_offer_reads_policies_of_any_profile_shape():
    duration = SimpleNamespace
    profile = SimpleNamespace(
        history=_Policy.KEEP_LAST, depth=7, reliability=_Policy.BEST_EFFORT,
        durability=_Policy.TRANSIENT_LOCAL, deadline=duration(nanoseconds=1_500_000_000),
        lifespan=duration(nanoseconds=INFINITE_NS), liveliness=_Policy.AUTOMATIC,
        liveliness_lease_duration=duration(nanoseconds=3), avoid_ros_namespace_conventions=1)
    assert qos_offer(profile) == QosOffer(
        history='keep_last', depth=7, reliability='best_effort', durability='transient_local',
        deadline_ns=1_500_000_000, lifespan_ns=INFINITE_NS, liveliness='automatic',
        liveliness_lease_duration_ns=3, avoid_ros_namespace_conventions=True)


def test_qos_offer_of_an_rclpy_profile():
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    profile = QoSProfile(depth=3, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=2))
    offer = qos_offer(profile)
    assert (offer.depth, offer.reliability, offer.durability) == (
        3, 'best_effort', 'transient_local')
    assert offer.history == 'keep_last' and offer.deadline_ns == 2_000_000_000


def test_flush_takes_queue_and_closes_chunk_until_stopped(tmp_path):
    recorder = _recorder(tmp_path)  # 1 MiB chunks: three tiny messages never fill one
    channel = recorder.open_channel('/imu', IMU, [QosOffer()], type_hash='', load=str)
    handle = FakeHandle(*[(bytes([i]), {'received_timestamp': 10 + i, 'source_timestamp': i})
                          for i in range(3)])
    recorder.record('/imu', 'subscription', recorder.drainer(
        handle, IMU, channel_id=channel.channel_id, limit=10))
    recorder.flush()
    # what a SIGKILL now leaves: the three messages in a whole chunk already on disk
    killed = (tmp_path / 'rec.mcap').read_bytes()
    (tmp_path / 'killed.mcap').write_bytes(killed)
    assert recover(tmp_path / 'killed.mcap', tmp_path / 'fixed.mcap').messages == {'/imu': 3}
    recorder.stop(BagWriteError('disk full'))
    handle.queue.append((b'after', {'received_timestamp': 99, 'source_timestamp': 9}))
    recorder.flush()  # stopped: takes nothing
    assert len(handle.queue) == 1 and recorder.message_count == 3
