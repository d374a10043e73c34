# SPDX-License-Identifier: Apache-2.0
"""Decoding the actuation topics from CDR as rclpy serializes them: geometry_msgs/Vector3Stamped
(the dipole), sensor_msgs/MagneticField (the field), sensor_msgs/JointState (the commands)."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState, MagneticField

from msm_ros.bag.cdr import decode_joint_state, decode_magnetic_field, decode_vector3_stamped
from msm_ros.bag.errors import UnknownSchemaError
from msm_ros.nodes.conversions import stamp_from_ns


def dipole(stamp_ns: int, frame: str, values) -> bytes:
    msg = Vector3Stamped()
    msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp_ns), frame
    msg.vector.x, msg.vector.y, msg.vector.z = values
    return serialize_message(msg)


def test_vector3_stamped_decodes_with_any_frame_id_length():
    payloads = [dipole(10**9 * k + 7, 'body' if k % 2 else 'base_link', (k, -2.5 * k, 1e-3))
                for k in range(5)]
    series = decode_vector3_stamped(payloads)
    assert series.stamp_ns.tolist() == [10**9 * k + 7 for k in range(5)]
    assert series.vector[:, 1].tolist() == [-2.5 * k for k in range(5)]
    assert series.frame_ids == ('base_link', 'body')


def test_magnetic_field_decodes_the_field_skipping_covariance():
    msg = MagneticField()
    msg.header.stamp, msg.header.frame_id = stamp_from_ns(42), 'imu_link'
    msg.magnetic_field.x, msg.magnetic_field.y, msg.magnetic_field.z = 2e-5, -1e-5, 3e-5
    msg.magnetic_field_covariance = [1e-14] * 9
    series = decode_magnetic_field([serialize_message(msg)])
    assert series.stamp_ns.tolist() == [42] and series.frame_ids == ('imu_link',)
    assert series.vector.tolist() == [[2e-5, -1e-5, 3e-5]]


def test_a_message_of_another_layout_is_refused_naming_the_type():
    with pytest.raises(UnknownSchemaError, match='MagneticField'):
        decode_magnetic_field([dipole(1, 'body', (1.0, 2.0, 3.0))])


def joints(stamp_ns: int, names, effort, position=()) -> bytes:
    msg = JointState()
    msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp_ns), 'body'
    msg.name, msg.effort, msg.position = list(names), list(effort), list(position)
    return serialize_message(msg)


def test_joint_state_decodes_names_and_efforts_after_any_fields():
    names = ('w1', 'wheel_two', 'w3')
    payloads = [joints(5, names, (0.1, -0.2, 0.3)),
                joints(6, names, (1e-3, 0.0, -1e-3), position=(1.0, 2.0, 3.0))]
    series = decode_joint_state(payloads)
    assert series.names == names and series.stamp_ns.tolist() == [5, 6]
    assert series.effort.tolist() == [[0.1, -0.2, 0.3], [1e-3, 0.0, -1e-3]]


def test_joint_state_of_another_joint_set_is_refused():
    with pytest.raises(UnknownSchemaError, match=r"joints \['a'\]"):
        decode_joint_state([joints(1, ('w1', 'w2'), (0.1, 0.2)), joints(2, ('a',), (0.1,))])
