# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes' wire codecs (msm_ros.nodes.wire) against rclpy's own serialization, bit for bit.

rmw leaves the alignment padding after frame_id uninitialised, so bytes are compared
outside it (and the codec's padding must be zero); NaN and ±inf take part, so floats are
compared by their bits.
"""

from __future__ import annotations

import struct
import subprocess
import sys

import pytest
from geometry_msgs.msg import WrenchStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from msm_ros.nodes.wire import (
    ImuDecoder,
    ImuEncoder,
    WireError,
    WrenchDecoder,
    WrenchEncoder,
    encode_clock,
)

NS = 1_000_000_000

# ROS strings are UTF-8: no NUL, no lone surrogates (rclpy cannot serialize those either)
frame_ids = st.text(st.characters(blacklist_characters='\0', blacklist_categories=('Cs',)),
                    max_size=24)
floats = st.floats(width=64, allow_nan=True, allow_infinity=True)
stamps = st.integers(-2 ** 31 * NS, 2 ** 31 * NS - 1)
triples = st.tuples(floats, floats, floats)
ninefold = st.lists(floats, min_size=9, max_size=9)


def _bits(values) -> bytes:
    return struct.pack(f'<{len(values)}d', *values)


def _padding(frame_id: str) -> slice:
    """Bytes between frame_id's NUL and the first float64, from the message start."""
    end = 16 + len(frame_id.encode()) + 1
    return slice(end, 4 + (end - 4 + 7) // 8 * 8)


def _assert_same_cdr(ours: bytes, theirs: bytes, frame_id: str) -> None:
    pad = _padding(frame_id)
    assert len(ours) == len(theirs)
    assert ours[:pad.start] == theirs[:pad.start]
    assert ours[pad.stop:] == theirs[pad.stop:]
    assert ours[pad] == bytes(pad.stop - pad.start)


def _imu(stamp_ns: int, frame_id: str, q, w, a, covariances) -> Imu:
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.header.frame_id = frame_id
    o = msg.orientation
    o.x, o.y, o.z, o.w = q
    v = msg.angular_velocity
    v.x, v.y, v.z = w
    acc = msg.linear_acceleration
    acc.x, acc.y, acc.z = a
    msg.orientation_covariance, msg.angular_velocity_covariance, \
        msg.linear_acceleration_covariance = covariances
    return msg


def _wrench(stamp_ns: int, frame_id: str, torque, force=(0.0, 0.0, 0.0)) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.header.frame_id = frame_id
    t, f = msg.wrench.torque, msg.wrench.force
    t.x, t.y, t.z = torque
    f.x, f.y, f.z = force
    return msg


@settings(max_examples=200, deadline=None)
@given(stamps, frame_ids, st.tuples(floats, floats, floats, floats), triples, triples,
       st.tuples(ninefold, ninefold, ninefold))
def test_imu_encoder_writes_the_bytes_rclpy_serializes(stamp, frame_id, q, w, a, cov):
    ours = ImuEncoder(frame_id, orientation_covariance=cov[0],
                      angular_velocity_covariance=cov[1],
                      linear_acceleration_covariance=cov[2]).encode(stamp, q, w, a)
    _assert_same_cdr(ours, serialize_message(_imu(stamp, frame_id, q, w, a, cov)), frame_id)
    back = deserialize_message(ours, Imu)
    assert back.header.frame_id == frame_id
    assert back.header.stamp.sec * NS + back.header.stamp.nanosec == stamp
    v = back.angular_velocity
    assert _bits((v.x, v.y, v.z)) == _bits(w)


@settings(max_examples=200, deadline=None)
@given(stamps, frame_ids, triples)
def test_wrench_encoder_writes_rclpy_bytes_with_zero_force(stamp, frame_id, torque):
    ours = WrenchEncoder(frame_id).encode(stamp, *torque)
    _assert_same_cdr(ours, serialize_message(_wrench(stamp, frame_id, torque)), frame_id)
    back = deserialize_message(ours, WrenchStamped)
    assert (back.wrench.force.x, back.wrench.force.y, back.wrench.force.z) == (0.0, 0.0, 0.0)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2 ** 31 * NS - 1))
def test_clock_encoder_writes_the_bytes_rclpy_serializes(stamp):
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(stamp, NS)
    assert encode_clock(stamp) == serialize_message(msg)


@settings(max_examples=200, deadline=None)
@given(stamps, frame_ids, st.tuples(floats, floats, floats, floats), triples, triples,
       st.tuples(ninefold, ninefold, ninefold))
def test_imu_decoder_reads_stamp_frame_and_rate_of_rclpy_bytes(stamp, frame_id, q, w, a, cov):
    stamp_ns, frame, *omega = ImuDecoder().decode(
        serialize_message(_imu(stamp, frame_id, q, w, a, cov)))
    assert (stamp_ns, frame) == (stamp, frame_id)
    assert _bits(omega) == _bits(w)


@settings(max_examples=200, deadline=None)
@given(stamps, frame_ids, triples, triples)
def test_wrench_decoder_reads_the_torque_not_the_force(stamp, frame_id, torque, force):
    stamp_ns, frame, *tau = WrenchDecoder().decode(
        serialize_message(_wrench(stamp, frame_id, torque, force)))
    assert (stamp_ns, frame) == (stamp, frame_id)
    assert _bits(tau) == _bits(torque)


def test_decoders_read_big_endian_cdr():
    import numpy as np
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=7, nanosec=9),
                                      frame_id='imu_link')
    vec = T['geometry_msgs/msg/Vector3']
    imu = T['sensor_msgs/msg/Imu'](
        header=header, orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9), angular_velocity=vec(x=0.5, y=-0.25, z=2.0),
        angular_velocity_covariance=np.zeros(9), linear_acceleration=vec(x=0.0, y=0.0, z=9.8),
        linear_acceleration_covariance=np.zeros(9))
    raw = bytes(store.serialize_cdr(imu, 'sensor_msgs/msg/Imu', little_endian=False))
    assert raw[:2] == b'\x00\x00'
    assert ImuDecoder().decode(raw) == (7 * NS + 9, 'imu_link', 0.5, -0.25, 2.0)


def test_decoder_keeps_decoding_as_frame_ids_change():
    decoder = ImuDecoder()
    for k in range(200):  # more distinct frame_ids than the decoder caches
        frame = f'f{k % 97}'
        raw = ImuEncoder(frame).encode(k, (0.0, 0.0, 0.0, 1.0), (float(k), 0.0, 0.0))
        assert decoder.decode(raw) == (k, frame, float(k), 0.0, 0.0)


@pytest.mark.parametrize('raw, names', [
    (b'', 'encapsulation'),
    (b'\x00\x07\x00\x00' + bytes(312), 'encapsulation 00070000'),  # XCDR2, not plain CDR
    (serialize_message(Imu())[:-8], '308 bytes'),  # truncated
    (serialize_message(WrenchStamped()), '68 bytes'),  # another type
])
def test_imu_decoder_names_bytes_that_are_not_an_imu(raw, names):
    with pytest.raises(WireError, match='sensor_msgs/msg/Imu') as error:
        ImuDecoder().decode(raw)
    assert names in str(error.value)


def test_decoder_rejects_a_frame_id_that_is_not_utf8():
    raw = bytearray(ImuEncoder('ab').encode(0, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0)))
    raw[16] = 0xff
    with pytest.raises(WireError, match=r"frame_id b'\\xffb' is not UTF-8"):
        ImuDecoder().decode(bytes(raw))


def test_encoders_name_values_that_cannot_be_serialized():
    with pytest.raises(WireError, match=r"frame_id .*'a\\x00b'"):
        WrenchEncoder('a\0b')
    with pytest.raises(WireError, match=r"frame_id '\\ud800' has no UTF-8 encoding"):
        ImuEncoder('\ud800')
    with pytest.raises(WireError, match=f'stamp {2 ** 31 * NS} ns is outside'):
        WrenchEncoder('body').encode(2 ** 31 * NS, 0.0, 0.0, 0.0)
    with pytest.raises(WireError, match=r'stamp must be an int of ns, got 1\.5'):
        encode_clock(1.5)
    with pytest.raises(WireError, match='angular_velocity_covariance needs 9 values, got 3'):
        ImuEncoder('body', angular_velocity_covariance=[1.0, 0.0, 0.0])
    with pytest.raises(WireError, match=r"angular velocity \(1.0, 'x', 0.0\)"):
        ImuEncoder('body').encode(0, (0.0, 0.0, 0.0, 1.0), (1.0, 'x', 0.0))


def test_wire_module_imports_no_rclpy():
    code = ('import sys, msm_ros.nodes.wire\n'
            "leaked = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('rclpy', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs'))\n"
            'assert not leaked, leaked\n')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
