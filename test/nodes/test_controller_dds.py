# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The running ``msm_controller`` fed through DDS like a real IMU: bad input, watchdog,
runtime parameters and QoS mismatches."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.nodes.conversions import stamp_from_ns, stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from msm_ros.physics.rigid_body import InertiaTensor
from support.peer import MS, OMEGA, Peer, reply, start_controller, torque

pytestmark = pytest.mark.dds

SIGMA = InertiaTensor.from_values([10.0, 5.0, 1.0])
LIMIT = 0.05  # N·m, below |τ(OMEGA)| so every good answer is saturated


def _set(peer: Peer, client, **values) -> list:
    request = SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg()
                    for name, value in values.items()])
    answer = reply(peer.executor, client, request, tries=4)  # idempotent: sent again
    assert answer is not None
    return answer.results


BAD = {  # cause → (stamp offset from the last good sample in ms, ω, frame_id)
    'non_finite': (1, (math.nan, 0.0, 0.0), 'body'),
    'absurd_rate': (1, (0.0, 1e6, 0.0), 'body'),
    'zero_stamp': (None, OMEGA, 'body'),
    'duplicate_stamp': (0, (0.1, 0.1, 0.1), 'body'),
    'out_of_order': (-1, OMEGA, 'body'),
    'wrong_frame': (1, OMEGA, 'camera'),
}


@pytest.mark.parametrize('cause', sorted(BAD))
def test_bad_imu_sample_gets_no_torque_is_diagnosed_node_lives(
        context, processes, cause: str) -> None:
    proc = start_controller(processes, f'torque_limit:={LIMIT}', 'imu_timeout:=30.0')
    peer = Peer(context)
    first = peer.connect(1000 * MS)
    assert np.linalg.norm(torque(first)) == pytest.approx(LIMIT)  # norm-limited ...
    omega = np.array(OMEGA)
    assert torque(first) @ omega == pytest.approx(0.0, abs=1e-12)  # ... and still τ·ω = 0
    np.testing.assert_allclose(np.cross(torque(first), MetriplecticLaw(SIGMA, 0.1).torque(omega)),
                               0.0, atol=1e-12)
    last = stamp_to_ns(first.header.stamp)
    offset, bad_omega, frame = BAD[cause]
    bad_stamp = 0 if offset is None else last + offset * MS
    before = len(peer.wrenches)
    for _ in range(3):  # best effort: the diagnostics say when one got through
        peer.send(bad_stamp, bad_omega, frame)
    status = peer.status(lambda v: v[f'rejected {cause}'] != '0')
    assert status['level'] == 1 and cause in status['message']
    assert len(peer.wrenches) == before  # not a single torque for a bad sample
    good = peer.connect(last + 10 * MS)  # still answering good samples ...
    assert np.all(np.isfinite(torque(good))) and np.linalg.norm(torque(good)) <= LIMIT * 1.0001
    assert proc.poll() is None  # ... and alive
    assert all(np.all(np.isfinite(torque(w))) and np.linalg.norm(torque(w)) <= LIMIT * 1.0001
               for w in peer.wrenches)


def test_non_imu_bytes_are_rejected_as_malformed_node_lives(context, processes) -> None:
    proc = start_controller(processes, 'imu_timeout:=30.0')
    peer = Peer(context)
    last = stamp_to_ns(peer.connect(1000 * MS).header.stamp)
    sample = Imu()
    sample.header.stamp, sample.header.frame_id = stamp_from_ns(last + MS), 'body'
    good = serialize_message(sample)
    garbage = [good[:-8],  # truncated
               good + bytes(8),  # too long for its frame_id
               b'\x00\x07' + good[2:],  # not plain CDR
               good[:4] + bytes(8) + b'\xff' * 4 + good[16:]]  # frame_id longer than it all
    before = len(peer.wrenches)
    for _ in range(3):  # best effort: the diagnostics say when they got through
        for raw in garbage:
            peer.imu.publish(raw)
    status = peer.status(lambda v: int(v['rejected malformed']) >= len(garbage))
    assert status['level'] == 1 and 'malformed' in status['message']
    assert len(peer.wrenches) == before  # not a single torque for them
    good_answer = peer.connect(last + 10 * MS)
    np.testing.assert_array_equal(torque(good_answer), torque(peer.find(last)))
    assert proc.poll() is None


def test_exact_resend_of_last_sample_gets_the_same_answer(context, processes) -> None:
    """A lockstep simulator re-sends its first sample until it hears an answer."""
    start_controller(processes, 'imu_timeout:=30.0')
    peer = Peer(context)
    first = peer.connect(0)  # simulated time starts at stamp 0
    stamp = stamp_to_ns(first.header.stamp)
    before = len(peer.wrenches)
    peer.send(stamp)
    spin_until(peer.executor, lambda: len(peer.wrenches) > before, 5.0)
    np.testing.assert_array_equal(torque(peer.wrenches[-1]), torque(first))
    status = peer.status(lambda v: v['rejected duplicate_stamp'] != '0')
    assert status['rejected duplicate_stamp'] == '1'


def test_watchdog_zeroes_once_within_twice_timeout_and_resumes(context, processes) -> None:
    timeout = 0.5
    start_controller(processes, 'imu_timeout:=30.0')
    peer = Peer(context)
    answer = peer.connect(time.time_ns())
    client = peer.node.create_client(SetParameters, '/msm_controller/set_parameters')
    assert client.wait_for_service(timeout_sec=20.0)
    [result] = _set(peer, client, imu_timeout=timeout)  # takes effect at run time
    assert result.successful
    for _ in range(10):  # a live stream stamped with the system clock, as a driver does
        peer.send(stamp := time.time_ns())
        answer = peer.answer(stamp, 0.2) or answer
    last_stamp = stamp_to_ns(answer.header.stamp)
    silent_from = len(peer.wrenches)
    spin_until(peer.executor, lambda: False, 4.0 * timeout)  # silence
    after = peer.wrenches[silent_from:]
    assert len(after) == 1, 'exactly one wrench during the silence'
    assert np.all(torque(after[0]) == 0.0)
    # the controller stamps the zero torque with its own clock
    assert stamp_to_ns(after[0].header.stamp) - last_stamp < 2.0 * timeout * 1e9
    status = peer.status(lambda v: v['state'] == 'timed_out')
    assert status['level'] == 2 and 'no imu' in status['message']
    resumed = peer.connect(time.time_ns())
    assert np.linalg.norm(torque(resumed)) > 0.0
    assert peer.status(lambda v: v['state'] == 'active')['level'] == 0


def test_parameter_updates_change_torque_rejections_leave_it(context, processes) -> None:
    start_controller(processes, 'imu_timeout:=30.0')
    peer = Peer(context)
    client = peer.node.create_client(SetParameters, '/msm_controller/set_parameters')
    assert client.wait_for_service(timeout_sec=20.0)
    first = peer.connect(1000 * MS)  # may re-send under later stamps until discovered
    stamp = stamp_to_ns(first.header.stamp)  # the last stamp sent: fresh ones come after it
    reference = torque(first)

    def answer() -> np.ndarray:
        nonlocal stamp
        stamp = stamp_to_ns(peer.connect(stamp + MS).header.stamp)
        return torque(peer.find(stamp))

    [result] = _set(peer, client, gain=0.3)
    assert result.successful
    np.testing.assert_allclose(answer(), 3.0 * reference, rtol=1e-12)
    for values, reason in [({'inertia': [1.0, -1.0, 2.0]}, 'positive definite'),
                           ({'inertia': [1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]},
                            'symmetric'),
                           ({'gain': math.nan}, 'finite'),
                           ({'torque_limit': -1.0}, 'out of range'),  # its descriptor range
                           ({'imu_timeout': 0.0}, 'out of range'),
                           ({'imu_frame_id': 'other'}, 'read-only')]:
        [result] = _set(peer, client, **values)
        assert not result.successful and reason in result.reason, (values, result.reason)
    np.testing.assert_allclose(answer(), 3.0 * reference, rtol=1e-12)
    [result] = _set(peer, client, torque_limit=0.01)
    assert result.successful
    limited = answer()
    assert np.linalg.norm(limited) == pytest.approx(0.01)
    np.testing.assert_allclose(limited / 0.01, reference / np.linalg.norm(reference),
                               atol=1e-12)
    assert all(r.successful for r in _set(peer, client, torque_limit=0.0, lowpass_cutoff_hz=1.0))
    filtered = answer()  # the filter starts from this sample: same ω, same torque
    np.testing.assert_allclose(filtered, 3.0 * reference, rtol=1e-12)
    stamp_before = stamp
    peer.send(stamp := stamp + 10 * MS, omega=(0.0, 0.0, 0.0))
    moved = peer.answer(stamp, 5.0)
    assert moved is not None and stamp > stamp_before
    # a 1 Hz filter passes only 1 − exp(−2π·0.01) ≈ 6 % of the step to zero
    assert 0.8 * np.linalg.norm(reference) < np.linalg.norm(torque(moved))


def test_incompatible_imu_qos_is_reported(context, processes) -> None:
    start_controller(processes, 'imu_qos_reliability:=reliable')
    peer = Peer(context, imu_qos=qos_profile_sensor_data)  # best effort: never delivered
    status = peer.status(lambda v: v['qos incompatible events'] != '0', timeout=30.0)
    assert status['level'] == 2 and 'incompatible QoS' in status['message']


def test_bias_estimated_at_rest_is_subtracted_from_later_samples(context, processes) -> None:
    bias = np.array([0.01, -0.02, 0.005])
    start_controller(processes, 'imu_timeout:=30.0', 'estimate_bias_at_rest:=true',
                     'rest_bias_samples:=5')
    peer = Peer(context)
    stamp = stamp_to_ns(peer.connect(1000 * MS, omega=tuple(bias)).header.stamp)
    for _ in range(4):  # the body is at rest: zero torque while the bias is averaged
        stamp = stamp_to_ns(peer.connect(stamp + MS, omega=tuple(bias)).header.stamp)
    assert all(np.all(torque(w) == 0.0) for w in peer.wrenches)
    moving = peer.connect(stamp + MS, omega=tuple(bias + np.array(OMEGA)))
    np.testing.assert_allclose(torque(moving), MetriplecticLaw(SIGMA, 0.1).torque(np.array(OMEGA)),
                               atol=1e-15)
