# SPDX-License-Identifier: Apache-2.0
"""The allocator's commands on the wire (msm_ros.nodes.wire.JointCommandsEncoder), held to
rclpy's deserialize_message."""

from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.wire import JointCommandsEncoder, WireError


@pytest.mark.parametrize('frame, joints', [('body', ['w1', 'w2', 'w3', 'w4']),
                                           ('', ['a']), ('base_link', ['x', 'long_name', 'yz']),
                                           ('b', ['motör', 'z'])])
def test_encoded_commands_round_trip_through_rclpy(frame, joints):
    encoder = JointCommandsEncoder(frame, joints)
    values = [0.25 * (k + 1) * (-1) ** k for k in range(len(joints))]
    stamp = 1_700_000_123_456_789_012
    commands, state = encoder.encode(stamp, values)
    array = deserialize_message(commands, Float64MultiArray)
    assert list(array.data) == values and not array.layout.dim
    joint = deserialize_message(state, JointState)
    assert stamp_to_ns(joint.header.stamp) == stamp and joint.header.frame_id == frame
    assert list(joint.name) == joints and list(joint.effort) == values
    assert not joint.position and not joint.velocity
    # rmw leaves junk in padding and after the end: compare what the bytes mean, and that
    # ours hold exactly rclpy's message up to its last double
    expected = JointState(name=joints, effort=values)
    expected.header.stamp, expected.header.frame_id = stamp_from_ns(stamp), frame
    assert deserialize_message(state, JointState) == deserialize_message(
        serialize_message(expected), JointState)
    assert serialize_message(expected)[len(state) - 8:len(state)] == state[-8:]


def test_wrong_command_count_or_bad_stamp_is_refused_naming_it():
    encoder = JointCommandsEncoder('body', ['w1', 'w2'])
    with pytest.raises(WireError, match='not 2 floats'):
        encoder.encode(0, [1.0])
    with pytest.raises(WireError, match='int32 seconds'):
        encoder.encode(2 ** 62, [1.0, 2.0])
