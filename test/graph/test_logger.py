# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_logger: what it writes is what rosbag2 writes, and it survives signals and bad disks."""

from __future__ import annotations

import math
import resource
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu

from msm_ros.bag.reader import read_bag
from msm_ros.bag.schema import schema_text
from msm_ros.nodes.runtime import spin_until
from support.paths import executable

pytestmark = pytest.mark.dds

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
COUNT = 200


def imu_message(i: int) -> Imu:
    msg = Imu()
    msg.header.frame_id = 'body'
    msg.header.stamp.sec, msg.header.stamp.nanosec = i, 1000 * i
    msg.angular_velocity.x, msg.angular_velocity.y = 0.25 * i, -1.0 / (i + 1)
    msg.orientation.w = 1.0
    return msg


def wrench_message(i: int) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = 'b' * (i % 11)  # varying frame_id lengths shift the CDR layout
    msg.header.stamp.sec = i
    msg.wrench.torque.z = 1e-3 * i
    return msg


@pytest.mark.parametrize('events', [False, True], ids=['single_threaded', 'events'])
def test_later_topics_round_trip_to_mcap_ros2_and_rosbags(events, context, tmp_path):
    """Under either executor: every message, with rosbag2's times (publish_time = the
    source timestamp, before log_time = the receipt)."""
    from rclpy.experimental.events_executor import EventsExecutor
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from msm_ros.nodes.logger import LoggerNode

    output = tmp_path / 'round_trip.mcap'
    args = ['--ros-args', '-p', f'output:={output}', '-p', 'discovery_period:=0.1']
    logger = LoggerNode(context=context, cli_args=args)  # topics: [] records all of them
    source = rclpy.create_node('source', context=context)  # topics that appear later
    imu_pub = source.create_publisher(Imu, 'imu', RELIABLE)
    wrench_pub = source.create_publisher(WrenchStamped, 'wrench', RELIABLE)
    executor = (EventsExecutor if events else SingleThreadedExecutor)(context=context)
    executor.add_node(source)
    executor.add_node(logger)
    assert spin_until(executor, lambda: imu_pub.get_subscription_count() > 0
                      and wrench_pub.get_subscription_count() > 0, 20.0)
    for i in range(COUNT):
        imu_pub.publish(imu_message(i))
        wrench_pub.publish(wrench_message(i))
    assert spin_until(executor, lambda: logger.writer.counts.get('/imu') == COUNT
                      and logger.writer.counts.get('/wrench') == COUNT, 20.0)
    executor.shutdown()
    logger.destroy_node()
    source.destroy_node()

    with open(output, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        for type_name in ('sensor_msgs/msg/Imu', 'geometry_msgs/msg/WrenchStamped'):
            assert schemas[type_name].encoding == 'ros2msg'
            assert schemas[type_name].data.decode() == schema_text(type_name)
        channels = {c.topic: c for c in summary.channels.values()}
        assert channels['/imu'].message_encoding == 'cdr'
        assert 'reliability: reliable' in channels['/imu'].metadata['offered_qos_profiles']
        assert channels['/imu'].metadata['topic_type_hash'].startswith('RIHS01_')
        decoded = {'/imu': [], '/wrench': []}
        for _, channel, message, ros_msg in reader.iter_decoded_messages():
            if channel.topic in decoded:
                decoded[channel.topic].append(ros_msg)
                assert 0 < message.log_time - message.publish_time < 10**9
    assert [m.header.stamp.sec for m in decoded['/imu']] == list(range(COUNT))
    assert [m.angular_velocity.y for m in decoded['/imu']] == [
        imu_message(i).angular_velocity.y for i in range(COUNT)]
    assert [m.header.frame_id for m in decoded['/wrench']] == [
        wrench_message(i).header.frame_id for i in range(COUNT)]

    with AnyReader([output], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as bag:
        stamps = {'/imu': [], '/wrench': []}
        torques = []
        for connection, _, raw in bag.messages():
            msg = bag.deserialize(raw, connection.msgtype)  # every topic, /rosout too
            if connection.topic not in stamps:
                continue
            stamps[connection.topic].append(msg.header.stamp.sec)
            if connection.topic == '/wrench':
                torques.append(msg.wrench.torque.z)
    assert sorted(stamps['/imu']) == sorted(stamps['/wrench']) == list(range(COUNT))
    assert sorted(torques) == [wrench_message(i).wrench.torque.z for i in range(COUNT)]

    series = read_bag(output).wrench()  # the vectorized decoder agrees with both libraries
    np.testing.assert_array_equal(np.sort(series.torque[:, 2]), sorted(torques))


def _record(output: Path, *params: str, preexec=None) -> subprocess.Popen:
    args = [executable('msm_logger'), '--ros-args', '-p', f'output:={output}', '-p',
            'topics:=[imu]', '-p', 'discovery_period:=0.1', *[a for p in params
                                                               for a in ('-p', p)]]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=preexec)
    return proc


def _publish(context, count: int, settle: float = 1.5) -> None:
    node = rclpy.create_node('signal_source', context=context)
    pub = node.create_publisher(Imu, 'imu', RELIABLE)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 20.0)
    for i in range(count):
        pub.publish(imu_message(i))
        if i % 50 == 49:
            executor.spin_once(timeout_sec=0.01)
    spin_until(executor, lambda: False, settle)  # let reliable delivery finish
    executor.shutdown()
    node.destroy_node()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_sigint_sigterm_finalize_file_with_every_message(context, tmp_path, signum):
    output = tmp_path / 'signal.mcap'
    proc = _record(output)
    try:
        _publish(context, COUNT)
        proc.send_signal(signum)
        log, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, log
    assert f'wrote {COUNT} messages' in log
    with open(output, 'rb') as f:
        reader = make_reader(f)
        statistics = reader.get_summary().statistics
        assert statistics.message_count == COUNT
        assert len(list(reader.iter_messages())) == COUNT


def test_after_sigkill_every_complete_chunk_stays_readable(context, tmp_path):
    output = tmp_path / 'killed.mcap'
    proc = _record(output, 'chunk_size:=4096', 'compression:=lz4', 'flush_period:=0.0')
    try:
        _publish(context, COUNT)
        proc.kill()
        proc.wait(timeout=30)
    finally:
        proc.kill()
    bag = read_bag(output)
    assert bag.damage, 'a killed recording has no summary, the reader must say so'
    stamps = bag.imu().stamp_ns // 1_000_000_000
    per_chunk = 4096 // len(serialize_message(imu_message(0))) + 1
    assert stamps.tolist() == list(range(stamps.size))  # a prefix, nothing garbled
    assert COUNT - per_chunk <= stamps.size < COUNT  # only the open chunk is lost


def test_sigkill_loses_at_most_the_last_flush_period(context, tmp_path):
    """100 Hz for 10 s into the default 1 MiB chunks (10 s of Imu fill a third of one):
    the flush_period of 1 s keeps all but the last second readable."""
    output = tmp_path / 'killed.mcap'
    proc = _record(output)
    rate, seconds = 100, 10.0
    try:
        node = rclpy.create_node('signal_source', context=context)
        pub = node.create_publisher(Imu, 'imu', RELIABLE)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 20.0)
        start = time.monotonic()
        for i in range(int(rate * seconds)):
            delay = start + i / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            msg = imu_message(0)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 10_000_000,
                                                                    1_000_000_000)
            pub.publish(msg)
        proc.kill()
        proc.wait(timeout=30)
        executor.shutdown()
        node.destroy_node()
    finally:
        proc.kill()
    bag = read_bag(output)
    assert bag.damage, 'a killed recording has no summary, the reader must say so'
    stamps = bag.imu().stamp_ns
    assert stamps.tolist() == [i * 10_000_000 for i in range(stamps.size)]  # a prefix
    readable = stamps.size / rate
    print(f'\nSIGKILL after {seconds:.0f} s at {rate} Hz: {readable:.2f} s readable '
          f'({stamps.size / (rate * seconds):.1%})')
    assert readable >= 8.5


def test_a_logger_killed_and_restarted_leaves_two_readable_files(context, tmp_path):
    first, second = tmp_path / 'first.mcap', tmp_path / 'second.mcap'
    proc = _record(first)
    try:
        _publish(context, COUNT)  # its settle (1.5 s) outlasts one flush_period
        proc.kill()
        proc.wait(timeout=30)
        proc = _record(second)
        _publish(context, COUNT)
        proc.send_signal(signal.SIGINT)
        log, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, log
    killed, finished = read_bag(first), read_bag(second)
    assert killed.damage and not finished.damage
    for bag in (killed, finished):  # the flush kept every message of the killed one too
        assert (bag.imu().stamp_ns // 1_000_000_000).tolist() == list(range(COUNT))


def test_unwritable_output_path_gives_one_clear_error(tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    proc = subprocess.run([executable('msm_logger'), '--ros-args', '-p',
                           f'output:={blocker / "bag.mcap"}'], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1
    assert 'cannot create bag file' in proc.stderr and 'Traceback' not in proc.stderr
    assert proc.stderr.count('cannot create') == 1


def test_disk_full_stops_recording_once_keeping_the_written(context, tmp_path):
    limit = 48 * 1024

    def small_disk() -> None:  # writes past `limit` bytes fail as on a full disk
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    output = tmp_path / 'full.mcap'
    proc = _record(output, 'chunk_size:=4096', 'compression:=none', preexec=small_disk)
    try:
        _publish(context, 1000, settle=2.0)
        proc.send_signal(signal.SIGINT)
        log, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert log.count('recording stopped') == 1, log
    assert 'File too large' in log
    assert proc.returncode == 1
    bag = read_bag(output)
    stamps = bag.imu().stamp_ns // 1_000_000_000
    assert 0 < stamps.size < 1000 and stamps.tolist() == list(range(stamps.size))


def test_msm_graph_records_by_default_and_not_with_no_record(tmp_path):
    for flag, expect_bag in (([], True), (['--no-record'], False)):
        folder = tmp_path / ('on' if expect_bag else 'off')
        folder.mkdir()
        subprocess.run([executable('msm_graph'), *flag, '--ros-args', '-p',
                        'simulator:duration:=1.0'], cwd=folder, check=True,
                       capture_output=True, timeout=120)
        bags = list(folder.glob('output/msm_graph_*.mcap'))
        assert len(bags) == (1 if expect_bag else 0)
        if expect_bag:  # the whole run: every sample from t = 0 to 1 s and its reply
            stamps = read_bag(bags[0]).wrench().stamp_ns
            assert np.unique(stamps).tolist() == [k * 100_000_000 for k in range(11)]


@pytest.mark.parametrize('node', ['simulator', 'msm_controller'])
def test_visualization_is_recorded_with_tf_matching_the_imu(tmp_path, node):
    """The simulator's scene (msm_graph --visualization) or the controller's (of the imu), the
    /tf the logger derives of its pose: attitude and L arrow are those of the imu samples."""
    bag = tmp_path / 'view.mcap'
    flag = ['--visualization'] if node == 'simulator' else []
    subprocess.run([executable('msm_graph'), '--bag', str(bag), *flag, '--ros-args', '-p',
                    'simulator:duration:=20.0', '-p', f'{node}:visualization:=true', '-p',
                    f'{node}:visualization_max_rate:=0.0'], check=True, capture_output=True,
                   timeout=120)
    imu = read_bag(bag).imu()
    by_stamp = {int(s): k for k, s in enumerate(imu.stamp_ns)}
    decoded: dict[str, list] = {'/pose': [], '/markers': [], '/tf': []}
    with open(bag, 'rb') as f:
        for _, channel, _, message in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=list(decoded)):
            decoded[channel.topic].append(message)
    stamps = [p.header.stamp.sec * 10 ** 9 + p.header.stamp.nanosec for p in decoded['/pose']]
    # every 0.5 s of sim time (the simulator's scene at t = 0 goes out before discovery)
    first = stamps[0] // 500_000_000
    assert stamps == [(first + k) * 500_000_000 for k in range(len(stamps))]
    assert first <= 1 and len(stamps) >= 39
    assert len(decoded['/tf']) == len(decoded['/markers']) == len(stamps)
    for stamp, pose, tf, markers in zip(stamps, decoded['/pose'], decoded['/tf'],
                                        decoded['/markers'], strict=True):
        k = by_stamp[stamp]
        o, r = pose.pose.orientation, tf.transforms[0].transform.rotation
        np.testing.assert_allclose([o.x, o.y, o.z, o.w], imu.orientation[k], atol=1e-12)
        assert [r.x, r.y, r.z, r.w] == [o.x, o.y, o.z, o.w]
        assert (tf.transforms[0].header.frame_id, tf.transforms[0].child_frame_id) == (
            'world', 'body')
        end = markers.markers[1].points[1]  # the L arrow, in the inertial frame
        momentum = np.array([10.0, 5.0, 1.0]) * imu.angular_velocity[k]
        expected = Rotation.from_quat(imu.orientation[k]).apply(momentum)
        np.testing.assert_allclose(np.array([end.x, end.y, end.z]) / math.hypot(
            end.x, end.y, end.z), expected / np.linalg.norm(expected), atol=1e-12)
