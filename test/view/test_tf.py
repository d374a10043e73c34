# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""/tf of a pose: schema against rosbags' type store, CDR, and a recording read back."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from msm_ros.bag.qos import QosOffer
from msm_ros.bag.recorder import Derived, Recorder
from msm_ros.bag.writer import BagWriter
from msm_ros.view.tf import (
    POSE_TYPE,
    TF_TOPIC,
    TF_TYPE,
    TF_TYPE_HASH,
    PoseToTf,
    decode_pose_stamped,
    tf_schema,
)
from support.bags import FakeHandle

STORE = get_typestore(Stores.ROS2_JAZZY)


def _pose(stamp_ns: int, quaternion=(0.1, -0.2, 0.3, 0.927), frame='world') -> bytes:
    message = PoseStamped()
    message.header.frame_id = frame
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
    o = message.pose.orientation
    o.x, o.y, o.z, o.w = quaternion
    return serialize_message(message)


def _split(schema: str) -> dict[str, str]:
    """The ros2msg text as {pkg/msg/Type: definition}."""
    parts = schema.split('=' * 80 + '\n')
    types = {TF_TYPE: parts[0]}
    for part in parts[1:]:
        header, _, body = part.partition('\n')
        package, name = header.removeprefix('MSG: ').split('/')
        types[f'{package}/msg/{name}'] = body
    return types


def test_tf_schema_defines_what_rosbags_type_store_knows():
    types = {}
    for name, text in _split(tf_schema()).items():
        types.update(get_types_from_msg(text, name))
    assert set(types) == {TF_TYPE, 'geometry_msgs/msg/TransformStamped', 'std_msgs/msg/Header',
                          'builtin_interfaces/msg/Time', 'geometry_msgs/msg/Transform',
                          'geometry_msgs/msg/Vector3', 'geometry_msgs/msg/Quaternion'}
    for name, (constants, fields) in types.items():
        assert STORE.fielddefs[name] == (constants, fields), name


def test_tf_type_hash_is_the_rihs01_of_rosbags():
    assert STORE.hash_rihs01(TF_TYPE) == TF_TYPE_HASH


def test_tf_of_a_pose_is_byte_equal_to_rosbags_serialization():
    raw = PoseToTf('body')(_pose(12_500_000_000))
    message = STORE.deserialize_cdr(raw, TF_TYPE)
    (transform,) = message.transforms
    assert (transform.header.stamp.sec, transform.header.stamp.nanosec) == (12, 500_000_000)
    assert (transform.header.frame_id, transform.child_frame_id) == ('world', 'body')
    rotation = transform.transform.rotation
    assert (rotation.x, rotation.y, rotation.z, rotation.w) == (0.1, -0.2, 0.3, 0.927)
    assert bytes(STORE.serialize_cdr(message, TF_TYPE)) == raw


@pytest.mark.parametrize('raw', [b'', b'\x00\x01\x00\x00\x01', _pose(0)[:30]])
def test_bytes_that_are_no_pose_raise_value_error(raw):
    with pytest.raises(ValueError, match='not a PoseStamped'):
        decode_pose_stamped(raw)


def test_recorded_pose_gives_tf_readable_by_rosbags_and_mcap(tmp_path):
    path = tmp_path / 'view.mcap'
    derived = Derived(POSE_TYPE, TF_TOPIC, TF_TYPE, tf_schema(), TF_TYPE_HASH, PoseToTf('body'))
    recorder = Recorder(BagWriter(path), (), {'/pose': derived})
    channel = recorder.open_channel('/pose', POSE_TYPE, [QosOffer()], type_hash='', load=str)
    stamps = [k * 500_000_000 for k in range(5)]
    handle = FakeHandle(*[(_pose(s), {'received_timestamp': s + 1, 'source_timestamp': s})
                          for s in stamps], (b'no pose', {'received_timestamp': 9,
                                                          'source_timestamp': 9}))
    recorder.record('/pose', 'subscription', recorder.drainer(
        handle, PoseStamped, channel_id=channel.channel_id, limit=100, topic='/pose'))
    recorder.drain()
    assert recorder.writer.counts == {'/pose': 6, TF_TOPIC: 5}  # no /tf of the malformed one
    recorder.close()
    with AnyReader([path]) as reader:
        tf = [c for c in reader.connections if c.topic == TF_TOPIC]
        read = [reader.deserialize(raw, c.msgtype).transforms[0]
                for c, _, raw in reader.messages(connections=tf)]
    assert [t.header.stamp.sec * 10 ** 9 + t.header.stamp.nanosec for t in read] == stamps
    assert {t.child_frame_id for t in read} == {'body'}
    with open(path, 'rb') as f:
        decoded = [m.transforms[0].header.frame_id for _, c, _, m in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=[TF_TOPIC])]
        f.seek(0)
        schemas = {s.name: s for s in make_reader(f).get_summary().schemas.values()}
    assert decoded == ['world'] * 5
    assert schemas[TF_TYPE].encoding == 'ros2msg'
    assert schemas[TF_TYPE].data.decode() == tf_schema()
