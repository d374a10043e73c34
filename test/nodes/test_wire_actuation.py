# SPDX-License-Identifier: Apache-2.0
"""The actuation topics on the wire (imu/mag, magnetorquer/dipole, joint_commands:
msm_ros.nodes.wire), held to rclpy's serialize_message / deserialize_message bit for bit."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState, MagneticField

from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.wire import (
    JointCommandsEncoder,
    JointStateDecoder,
    MagneticFieldDecoder,
    MagneticFieldEncoder,
    Vector3StampedDecoder,
    Vector3StampedEncoder,
    WireError,
)

STAMP = 1_700_000_123_456_789_012
FRAMES = ['body', '', 'imu_link', 'sensör', 'a' * 9]
VECTOR = (0.25, -1.5e-5, 3.0e7)


def _without_padding(raw: bytes, frame: str) -> bytes:
    """``raw`` with the padding after frame_id zeroed: rmw leaves junk there."""
    end = 16 + len(frame.encode()) + 1
    return raw[:end] + bytes(-(end - 4) % 8) + raw[end + -(end - 4) % 8:]


def _stamped(message, frame: str):
    message.header.stamp, message.header.frame_id = stamp_from_ns(STAMP), frame
    return message


@pytest.mark.parametrize('frame', FRAMES)
def test_encoded_magnetic_field_is_rclpy_bytes_bit_for_bit(frame):
    covariance = [4e-14 * (k % 4 == 0) for k in range(9)]
    raw = MagneticFieldEncoder(frame, covariance=covariance).encode(STAMP, *VECTOR)
    expected = _stamped(MagneticField(), frame)
    b = expected.magnetic_field
    b.x, b.y, b.z = VECTOR
    expected.magnetic_field_covariance = covariance
    reference = serialize_message(expected)
    assert deserialize_message(raw, MagneticField) == expected
    assert raw == _without_padding(reference, frame)
    assert MagneticFieldDecoder().decode(reference) == (STAMP, frame, *VECTOR)


@pytest.mark.parametrize('frame', FRAMES)
def test_the_encoded_dipole_is_rclpys_serialization_bit_for_bit(frame):
    raw = Vector3StampedEncoder(frame).encode(STAMP, *VECTOR)
    expected = _stamped(Vector3Stamped(), frame)
    expected.vector.x, expected.vector.y, expected.vector.z = VECTOR
    reference = serialize_message(expected)
    assert deserialize_message(raw, Vector3Stamped) == expected
    assert raw == _without_padding(reference, frame)
    assert Vector3StampedDecoder().decode(reference) == (STAMP, frame, *VECTOR)


@pytest.mark.parametrize('frame, names, position, velocity, effort', [
    ('body', ['w1', 'w2', 'w3', 'w4'], [], [], [0.5, -0.25, 1e-3, 2.0]),
    ('', ['a'], [1.0], [2.0, 3.0], [4.0]),
    ('b', ['motör', 'z', 'long_name'], [0.1, 0.2, 0.3], [], [1.0, 2.0, 3.0]),
    ('base_link', [], [], [], []),
    ('x', ['a', 'b'], [], [], [1.0]),  # refused later by the motor model, read as it is
])
def test_serialized_joint_state_decodes_to_names_and_efforts(frame, names, position,
                                                                   velocity, effort):
    message = _stamped(JointState(name=names, position=position, velocity=velocity,
                                  effort=effort), frame)
    assert JointStateDecoder().decode(serialize_message(message)) == (
        STAMP, frame, tuple(names), tuple(effort))


def test_the_allocators_joint_commands_decode_to_what_it_encoded():
    _, state = JointCommandsEncoder('body', ['w1', 'w2', 'w3']).encode(STAMP, [1.0, 2.0, 3.0])
    stamp, frame, names, efforts = JointStateDecoder().decode(state)
    assert (stamp, frame, names, efforts) == (STAMP, 'body', ('w1', 'w2', 'w3'),
                                              (1.0, 2.0, 3.0))
    assert stamp_to_ns(deserialize_message(state, JointState).header.stamp) == stamp


def test_the_decoders_read_big_endian_cdr_as_well():
    big = (b'\x00\x00\x00\x00' + (0).to_bytes(4, 'big') + (7).to_bytes(4, 'big')
           + (2).to_bytes(4, 'big') + b'b\x00' + bytes(2) + b''.join(
               v.to_bytes(8, 'big') for v in (0, 0, 0)))
    assert Vector3StampedDecoder().decode(big) == (7, 'b', 0.0, 0.0, 0.0)


@pytest.mark.parametrize('raw', [b'', b'\x00\x01\x00\x00', b'\x07' * 40,
                                 JointCommandsEncoder('b', ['a']).encode(0, [1.0])[1][:-3]])
def test_non_joint_state_bytes_are_refused_naming_the_type(raw):
    with pytest.raises(WireError, match='sensor_msgs/msg/JointState'):
        JointStateDecoder().decode(raw)


def test_bytes_of_another_type_are_no_magnetic_field_or_dipole():
    dipole = serialize_message(Vector3Stamped())
    with pytest.raises(WireError, match='sensor_msgs/msg/MagneticField'):
        MagneticFieldDecoder().decode(dipole)
    with pytest.raises(WireError, match='geometry_msgs/msg/Vector3Stamped'):
        Vector3StampedDecoder().decode(serialize_message(MagneticField()))


def test_bad_vector_or_covariance_is_refused_naming_it():
    with pytest.raises(WireError, match=r"dipole \(1.0, 'x', 0.0\) A·m² is not 3 floats"):
        Vector3StampedEncoder('body').encode(0, 1.0, 'x', 0.0)
    with pytest.raises(WireError, match='magnetic_field_covariance needs 9 values, got 2'):
        MagneticFieldEncoder('imu', covariance=[1.0, 2.0])
    with pytest.raises(WireError, match='int32 seconds'):
        MagneticFieldEncoder('imu').encode(2 ** 62, 0.0, 0.0, 0.0)
