# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Schema text by rosbag2's rule; split files; each file finalized and readable alone."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.decoder import DecoderFactory

from msm_ros.bag.errors import BagWriteError
from msm_ros.bag.reader import read_bag
from msm_ros.bag.schema import msg_file, schema_text
from msm_ros.bag.writer import BagWriter

SEPARATOR = '\n' + '=' * 80 + '\nMSG: '


def expected(root: str, dependencies: list[str]) -> str:
    """rosbag2's concatenation written out: dependencies in the order a depth-first walk
    over sorted field types visits them (worked out by hand for each type below)."""
    text = msg_file(root).read_text()
    for name in dependencies:
        text += SEPARATOR + name + '\n' + msg_file(name).read_text()
    return text


@pytest.mark.parametrize('root, dependencies', [
    # WrenchStamped: {geometry_msgs/Wrench → {Vector3}, std_msgs/Header → {Time}}
    ('geometry_msgs/msg/WrenchStamped', ['geometry_msgs/Wrench', 'geometry_msgs/Vector3',
                                         'std_msgs/Header', 'builtin_interfaces/Time']),
    # Imu: Quaternion, Vector3 (once, though used three times), Header → Time
    ('sensor_msgs/msg/Imu', ['geometry_msgs/Quaternion', 'geometry_msgs/Vector3',
                             'std_msgs/Header', 'builtin_interfaces/Time']),
    # DiagnosticArray: unqualified DiagnosticStatus → KeyValue, then the Header
    ('diagnostic_msgs/msg/DiagnosticArray', ['diagnostic_msgs/DiagnosticStatus',
                                             'diagnostic_msgs/KeyValue', 'std_msgs/Header',
                                             'builtin_interfaces/Time']),
])
def test_schema_text_follows_the_rosbag2_concatenation_rule(root, dependencies):
    text = schema_text(root)
    assert text == expected(root, dependencies)
    assert text.count('=' * 80) == len(dependencies)
    # Foxglove/mcap_ros2 resolve every MSG: block: the text defines every nested type.
    types = generate_dynamic(root, text)
    assert root in types


def _payloads(count: int) -> list[bytes]:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu
    out = []
    for i in range(count):
        msg = Imu()
        msg.header.stamp.sec = i
        msg.angular_velocity.z = float(i)
        out.append(serialize_message(msg))
    return out


def test_split_by_size_names_files_like_rosbag2_each_complete(tmp_path):
    payloads = _payloads(300)
    bag_dir = tmp_path / 'run'
    with BagWriter(bag_dir, split_size=20_000, chunk_size=4096) as writer:
        channel = writer.add_channel('/imu', 'sensor_msgs/msg/Imu')
        for i, data in enumerate(payloads):
            writer.write(channel, data, log_time=10 * i, publish_time=10 * i)
    files = sorted(bag_dir.glob('*.mcap'))
    assert len(files) >= 3
    assert [f.name for f in files] == sorted(f'run_{i}.mcap' for i in range(len(files)))
    seen = []
    for path in files:
        with open(path, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            assert reader.get_summary().statistics.message_count > 0  # finalized alone
            seen += [m.angular_velocity.z for *_, m in reader.iter_decoded_messages()]
        assert path.stat().st_size < 20_000 + 8192  # a file ends at the first chunk over
    assert seen == [float(i) for i in range(300)]
    metadata = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    assert info['relative_file_paths'] == [f.name for f in files]
    assert info['message_count'] == 300
    np.testing.assert_array_equal(read_bag(bag_dir).imu().angular_velocity[:, 2],
                                  np.arange(300.0))


def test_split_by_duration_starts_a_file_per_interval(tmp_path):
    payloads = _payloads(100)
    with BagWriter(tmp_path / 'timed.mcap', split_duration_ns=25) as writer:
        channel = writer.add_channel('/imu', 'sensor_msgs/msg/Imu')
        for i, data in enumerate(payloads):
            writer.write(channel, data, log_time=i, publish_time=i)
    assert [p.name for p in writer.paths] == [f'timed_{i}.mcap' for i in range(4)]
    for path in writer.paths:
        with open(path, 'rb') as f:
            assert make_reader(f).get_summary().statistics.message_count == 25


def test_rosbags_reads_a_split_bag_directory(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with BagWriter(tmp_path / 'dir_bag', split_size=10_000) as writer:
        channel = writer.add_channel('/imu', 'sensor_msgs/msg/Imu')
        for i, data in enumerate(_payloads(120)):
            writer.write(channel, data, log_time=i, publish_time=i)
    with AnyReader([tmp_path / 'dir_bag'],
                   default_typestore=get_typestore(Stores.ROS2_JAZZY)) as bag:
        values = [bag.deserialize(raw, c.msgtype).angular_velocity.z
                  for c, _, raw in bag.messages()]
    assert values == [float(i) for i in range(120)]


def test_writer_names_the_path_it_cannot_create(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    with pytest.raises(BagWriteError, match='cannot create bag file'):
        BagWriter(blocker / 'sub' / 'bag.mcap')


def test_offered_qos_yaml_and_adapted_request_follow_rosbag2():
    from rosbags.rosbag2.metadata import parse_qos

    from msm_ros.bag.qos import INFINITE_NS, QosOffer, adapted_request, offered_qos_yaml
    reliable = QosOffer(depth=7, durability='transient_local', deadline_ns=1_500_000_000)
    best_effort = QosOffer(reliability='best_effort')
    profiles = yaml.safe_load(offered_qos_yaml([reliable, best_effort]))
    assert profiles[0]['deadline'] == {'sec': 1, 'nsec': 500_000_000}
    assert profiles[1]['lifespan'] == {'sec': INFINITE_NS // 10**9, 'nsec': INFINITE_NS % 10**9}
    assert [p['reliability'] for p in profiles] == ['reliable', 'best_effort']
    parsed = parse_qos(offered_qos_yaml([reliable]))  # what rosbags reads back
    assert parsed[0].depth == 7 and parsed[0].durability.name == 'TRANSIENT_LOCAL'
    # Request only what every publisher offers, so the recorder hears all of them.
    assert adapted_request([reliable, best_effort]) == ('best_effort', 'volatile')
    assert adapted_request([reliable, reliable]) == ('reliable', 'transient_local')
