# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""rosbag2 SQLite3 bags read as the same recording in MCAP does: one recording written both
ways by an independent writer (rosbags), compared array by array and through msm_analyze."""

from __future__ import annotations

import json
import sqlite3
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from msm_ros.apps.analyze import main
from msm_ros.bag import (
    IMU_TYPE,
    WRENCH_TYPE,
    BagError,
    MissingTopicError,
    bag_files,
    decode_imu,
    decode_wrench_stamped,
    read_bag,
)
from support.bags import MOMENTS, assert_same, payloads, trajectory

STORE = get_typestore(Stores.ROS2_JAZZY)
STRING = 'std_msgs/msg/String'
#: Storage, rosbag2 compression: SQLite3 (Humble's and Iron's default), also with zstd per
#: message and per file; MCAP as the reference.
VARIANTS = {'sqlite3': (StoragePlugin.SQLITE3, CompressionMode.NONE),
            'sqlite3-zstd-message': (StoragePlugin.SQLITE3, CompressionMode.MESSAGE),
            'sqlite3-zstd-file': (StoragePlugin.SQLITE3, CompressionMode.FILE),
            'mcap': (StoragePlugin.MCAP, CompressionMode.NONE)}


def record(path: Path, topics: dict[str, tuple[str, list[bytes]]], variant: str) -> Path:
    """The topics' messages with rosbags' Writer, interleaved: message k of every topic at
    log time k ms + 1 µs per topic."""
    storage, compression = VARIANTS[variant]
    writer = Writer(path, version=9, storage_plugin=storage)
    writer.set_compression(compression, CompressionFormat.ZSTD)
    with writer:
        connections = {topic: writer.add_connection(topic, type_name, typestore=STORE)
                       for topic, (type_name, _) in topics.items()}
        for k in range(max(len(data) for _, data in topics.values())):
            for n, (topic, (_, data)) in enumerate(topics.items()):
                if k < len(data):
                    writer.write(connections[topic], k * 1_000_000 + n * 1000, data[k])
    return path


def strings(count: int) -> list[bytes]:
    T = STORE.types
    return [STORE.serialize_cdr(T[STRING](f'note {k}'), STRING) for k in range(count)]


@pytest.fixture(scope='module')
def messages():
    return {'/robot/imu': (IMU_TYPE, payloads(IMU_TYPE, 700, 11)),
            '/robot/wrench': (WRENCH_TYPE, payloads(WRENCH_TYPE, 500, 12)),
            '/notes': (STRING, strings(40))}


@pytest.fixture(scope='module')
def bags(messages, tmp_path_factory):
    folder = tmp_path_factory.mktemp('storages')
    return {variant: record(folder / variant, messages, variant) for variant in VARIANTS}


@pytest.mark.parametrize('variant', [v for v in VARIANTS if v != 'mcap'])
def test_sqlite3_bag_reads_the_same_arrays_as_the_mcap_bag(bags, messages, variant):
    seen = []
    sqlite, mcap = read_bag(bags[variant], progress=lambda *a: seen.append(a)), \
        read_bag(bags['mcap'])
    assert sqlite.storage == 'sqlite3' and mcap.storage == 'mcap'
    assert all(p.suffix in ('.db3', '.zstd') for p in sqlite.paths)
    assert not sqlite.damage and not mcap.damage
    assert sqlite.channels == mcap.channels == {t: kind for t, (kind, _) in messages.items()}
    assert_same(sqlite.imu('/robot/imu'), mcap.imu('/robot/imu'))
    assert_same(sqlite.wrench('/robot/wrench'), mcap.wrench('/robot/wrench'))
    # ... and both are the payloads decoded at once (frame_ids and byte orders vary).
    assert_same(sqlite.imu('/robot/imu'), decode_imu(messages['/robot/imu'][1]))
    assert_same(sqlite.wrench('/robot/wrench'),
                decode_wrench_stamped(messages['/robot/wrench'][1]))
    for topic in messages:
        np.testing.assert_array_equal(sqlite.topics[topic].log_time_ns,
                                      mcap.topics[topic].log_time_ns)
        assert sqlite.topics[topic].schema_encoding == 'ros2msg'
    assert sqlite.topics['/notes'].series is None and sqlite.topics['/notes'].count == 40
    total = sum(p.stat().st_size for p in sqlite.paths)
    assert seen[-1] == (total, total) and all(a <= b for (a, _), (b, _) in pairwise(seen))


def test_mcap_with_rosbag2_message_compression_is_decompressed(messages, tmp_path):
    # rosbag2 --compression-mode message zstd-compresses each payload inside the MCAP file.
    bag = tmp_path / 'compressed'
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    with writer:
        connection = writer.add_connection('/robot/imu', IMU_TYPE, typestore=STORE)
        for k, data in enumerate(messages['/robot/imu'][1]):
            writer.write(connection, k, data)
    recording = read_bag(bag)
    assert recording.storage == 'mcap'
    assert_same(recording.imu('/robot/imu'), decode_imu(messages['/robot/imu'][1]))


def test_topics_asked_for_are_decoded_and_every_topic_is_listed(bags):
    recording = read_bag(bags['sqlite3'], topics=['robot/imu'])
    assert list(recording.topics) == ['/robot/imu']
    assert set(recording.channels) == {'/robot/imu', '/robot/wrench', '/notes'}
    with pytest.raises(MissingTopicError, match=r"'/robot/wrench' was not read from .*: "
                       'read_bag was given the topics /robot/imu$'):
        recording.wrench('/robot/wrench')


def test_bare_db3_and_folder_without_metadata_read_the_same(bags, tmp_path):
    reference = read_bag(bags['sqlite3']).imu('/robot/imu')
    (db3,) = bag_files(bags['sqlite3'])
    assert db3.suffix == '.db3'
    assert_same(read_bag(db3).imu('/robot/imu'), reference)
    folder = tmp_path / 'reindex_me'  # what a crash leaves: the database, no metadata.yaml
    folder.mkdir()
    (folder / db3.name).write_bytes(db3.read_bytes())
    assert_same(read_bag(folder).imu('/robot/imu'), reference)


def test_humble_sqlite3_bag_decodes_by_type_name(bags, tmp_path):
    """Humble's rosbag2 (SQLite3 schema version 3) stores no message definitions: the type
    name and serialization_format cdr name the layout."""
    (db3,) = bag_files(bags['sqlite3'])
    old = tmp_path / 'humble.db3'
    old.write_bytes(db3.read_bytes())
    with sqlite3.connect(old) as connection:  # the schema 3 tables, as Humble writes them
        connection.executescript('DROP TABLE message_definitions;'
                                 'ALTER TABLE topics DROP COLUMN type_description_hash;'
                                 "UPDATE schema SET schema_version = 3, ros_distro = 'humble';")
    recording = read_bag(old)
    assert recording.topics['/robot/imu'].schema_encoding == ''
    assert_same(recording.imu('/robot/imu'), read_bag(db3).imu('/robot/imu'))


@pytest.mark.parametrize('damage', ['truncated', 'overwritten', 'empty'])
def test_corrupt_db3_is_a_bag_error_naming_the_file(bags, tmp_path, capsys, damage):
    bag = tmp_path / damage
    bag.mkdir()
    (db3,) = bag_files(bags['sqlite3'])
    data = db3.read_bytes()
    (bag / 'metadata.yaml').write_bytes((db3.parent / 'metadata.yaml').read_bytes())
    (bag / db3.name).write_bytes({'truncated': data[:len(data) // 2],
                                  'overwritten': b'not a database' * 300,
                                  'empty': b''}[damage])
    with pytest.raises(BagError, match=f'{bag} is not a readable rosbag2 bag: Cannot open '
                       'database'):
        read_bag(bag)
    assert main([str(bag), '--gain', '0.1', '-o', str(tmp_path / 'out')]) == 2
    assert 'is not a readable rosbag2 bag' in capsys.readouterr().err


def test_messages_left_in_wal_of_killed_recorder_are_flagged(messages, tmp_path):
    """rosbag2's resilient preset records in WAL mode; a recorder killed before it closes
    the database leaves the last messages in ``<db3>-wal``, which rosbags does not read."""
    imu = messages['/robot/imu'][1]
    bag = record(tmp_path / 'resilient', {'/robot/imu': (IMU_TYPE, imu[:400])}, 'sqlite3')
    (db3,) = bag_files(bag)
    live = sqlite3.connect(db3)  # the recorder, still running: the WAL is not merged yet
    try:
        assert live.execute('PRAGMA journal_mode=WAL').fetchone() == ('wal',)
        live.execute('PRAGMA wal_autocheckpoint=0')
        live.executemany('INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?, ?)',
                         [(k * 1_000_000, data) for k, data in enumerate(imu[400:], 400)])
        live.commit()
        killed = tmp_path / 'killed'
        killed.mkdir()
        for name in ('metadata.yaml', db3.name, db3.name + '-wal'):
            (killed / name).write_bytes((bag / name).read_bytes())  # what the crash left
    finally:
        live.close()
    recording = read_bag(killed)
    assert recording.topics['/robot/imu'].count == 400
    (note,) = recording.damage
    assert f'{killed / db3.name}-wal: ' in note and 'write-ahead log are not read' in note
    merged = sqlite3.connect(killed / db3.name)  # what the note says to do
    merged.execute('PRAGMA wal_checkpoint')
    merged.close()
    recording = read_bag(killed)
    assert not recording.damage
    assert_same(recording.imu('/robot/imu'), decode_imu(imu))


def write_trajectory(path: Path, variant: str, gain: float) -> Path:
    t, momentum = trajectory([1.0, 0.03, 0.03], gain, 200.0)
    omega = momentum / MOMENTS
    torque = gain * (np.sum(omega**2, 1)[:, None] * momentum
                     - np.sum(omega * momentum, 1)[:, None] * omega)
    T = STORE.types
    imus, wrenches = [], []
    for k, ns in enumerate(np.round(t * 1e9).astype(np.int64).tolist()):
        header = T['std_msgs/msg/Header'](T['builtin_interfaces/msg/Time'](
            *divmod(ns, 1_000_000_000)), 'body')
        zero = T['geometry_msgs/msg/Vector3'](0.0, 0.0, 0.0)
        imus.append(STORE.serialize_cdr(T[IMU_TYPE](
            header, T['geometry_msgs/msg/Quaternion'](0.0, 0.0, 0.0, 1.0), np.zeros(9),
            T['geometry_msgs/msg/Vector3'](*omega[k]), np.zeros(9), zero, np.zeros(9)),
            IMU_TYPE))
        wrenches.append(STORE.serialize_cdr(T[WRENCH_TYPE](header, T['geometry_msgs/msg/Wrench'](
            zero, T['geometry_msgs/msg/Vector3'](*torque[k]))), WRENCH_TYPE))
    return record(path, {'/robot/imu': (IMU_TYPE, imus), '/robot/wrench': (WRENCH_TYPE, wrenches),
                         '/notes': (STRING, strings(3))}, variant)


def test_msm_analyze_gives_the_same_summary_for_sqlite3_and_mcap(tmp_path, capsys):
    summaries, reports = {}, {}
    for variant in ('sqlite3', 'mcap'):
        bag = write_trajectory(tmp_path / variant, variant, 0.1)
        out = tmp_path / f'{variant}_analysis'
        assert main([str(bag), '-o', str(out), '--inertia', *map(str, MOMENTS), '--gain',
                     '0.1', '--imu-topic', '/robot/imu', '--wrench-topic', '/robot/wrench',
                     '--replay', '--no-plots']) == 0
        summaries[variant] = json.loads((out / 'summary.json').read_text())
        reports[variant] = capsys.readouterr().out.splitlines()[:-1]  # less 'wrote ...'
        assert summaries[variant].pop('bag') == [str(p) for p in bag_files(bag)]
    assert summaries['sqlite3'] == summaries['mcap']
    assert summaries['mcap']['samples'] == 2001 and summaries['mcap']['complete'] is True
    assert summaries['mcap']['replay']['matched'] == 2001
    np.testing.assert_allclose(  # the torque law on the recorded ω is the recorded torque
        summaries['mcap']['replay']['max_abs_difference'], 0.0, atol=1e-15)
    assert reports['sqlite3'] == reports['mcap']


@pytest.mark.parametrize('variant', ['sqlite3', 'mcap'])
def test_missing_topic_error_lists_topics_with_types(bags, tmp_path, capsys, variant):
    assert main([str(bags[variant]), '--gain', '0.1', '-o', str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "topic '/imu' is not in" in err
    assert ('it has /notes (std_msgs/msg/String), /robot/imu (sensor_msgs/msg/Imu), '
            '/robot/wrench (geometry_msgs/msg/WrenchStamped); did you mean --imu-topic '
            '/robot/imu?') in err
    assert main([str(bags[variant]), '--gain', '0.1', '--imu-topic', '/robot/imu',
                 '--wrench-topic', '/wrench', '--replay', '-o', str(tmp_path)]) == 2
    assert 'did you mean --wrench-topic /robot/wrench?' in capsys.readouterr().err
    assert main([str(bags[variant]), '--gain', '0.1', '--imu-topic', '/notes', '-o',
                 str(tmp_path)]) == 2
    assert ("topic /notes has type 'std_msgs/msg/String', expected sensor_msgs/msg/Imu; did "
            'you mean --imu-topic /robot/imu?') in capsys.readouterr().err
    # The library's own message, without a command-line option.
    with pytest.raises(MissingTopicError, match=r'; none is a std_msgs/msg/Bool$'):
        read_bag(bags[variant], topics=['/flag']).topic('/flag', 'std_msgs/msg/Bool')
