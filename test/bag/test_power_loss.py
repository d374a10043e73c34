# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Bounded loss and recovery: flushed chunks survive, a cut file reads as far as its last
whole chunk, and ``msm_analyze IN --recover OUT`` rewrites it into a valid indexed MCAP."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from msm_ros.apps import analyze
from msm_ros.bag.cdr import IMU_TYPE, WRENCH_TYPE
from msm_ros.bag.errors import BagError
from msm_ros.bag.reader import read_bag
from msm_ros.bag.recover import recover
from msm_ros.bag.writer import BagWriter
from support.bags import payloads

MS = 1_000_000
COUNT = 600


def _record(path: Path, *, chunk_size: int = 8192, count: int = COUNT) -> Path:
    """imu message k at log time 2k ms, wrench k at 2k+1 ms: every log time is distinct."""
    imu, wrench = payloads(IMU_TYPE, count, seed=1), payloads(WRENCH_TYPE, count, seed=2)
    with BagWriter(path, chunk_size=chunk_size, compression='zstd') as writer:
        channels = writer.add_channel('/imu', IMU_TYPE), writer.add_channel('/wrench',
                                                                            WRENCH_TYPE)
        for k in range(count):
            writer.write(channels[0], imu[k], 2 * k * MS, 2 * k * MS)
            writer.write(channels[1], wrench[k], (2 * k + 1) * MS, (2 * k + 1) * MS)
    return path


def _chunk_ends(path: Path) -> list[tuple[int, int]]:
    """(byte after the chunk record, last log time in it) of each chunk, in file order."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return sorted((c.chunk_start_offset + c.chunk_length, c.message_end_time)
                  for c in summary.chunk_indexes)


def _log_times(bag) -> np.ndarray:
    return np.sort(np.concatenate([t.log_time_ns for t in bag.topics.values()]))


def _cut(source: Path, target: Path, size: int) -> Path:
    with open(source, 'rb') as stream:
        target.write_bytes(stream.read(size))
    return target


@pytest.fixture(scope='module')
def finished(tmp_path_factory) -> Path:
    return _record(tmp_path_factory.mktemp('power') / 'finished.mcap')


def test_flush_closes_the_chunk_so_a_copy_of_the_open_file_reads(tmp_path):
    path = tmp_path / 'open.mcap'
    data = payloads(IMU_TYPE, 60, seed=3)
    writer = BagWriter(path, chunk_size=1 << 20)  # far more than 60 messages fill
    channel = writer.add_channel('/imu', IMU_TYPE)
    for k in range(50):
        writer.write(channel, data[k], k * MS, k * MS)
    writer.flush()
    for k in range(50, 60):  # written after the flush: in the open chunk only
        writer.write(channel, data[k], k * MS, k * MS)
    killed = shutil.copy(path, tmp_path / 'killed.mcap')  # what a SIGKILL now leaves
    writer.close()
    bag = read_bag(killed)
    assert bag.damage
    assert bag.topics['/imu'].log_time_ns.tolist() == [k * MS for k in range(50)]
    assert read_bag(path).topics['/imu'].count == 60


@pytest.mark.parametrize('fsync', [False, True])
def test_fsync_option_syncs_the_file_at_each_flush_and_on_close(tmp_path, monkeypatch, fsync):
    synced: list[int] = []
    monkeypatch.setattr(os, 'fsync', synced.append)
    writer = BagWriter(tmp_path / 'sync.mcap', fsync=fsync)
    channel = writer.add_channel('/imu', IMU_TYPE)
    writer.write(channel, payloads(IMU_TYPE, 1, seed=4)[0], 0, 0)
    writer.flush()
    after_flush = len(synced)
    writer.close()
    assert (after_flush, len(synced) > after_flush) == ((1, True) if fsync else (0, False))


def test_power_loss_in_last_64_kib_recovers_every_whole_chunk(finished, tmp_path):
    size = finished.stat().st_size
    assert size > 3 * 65536, 'the recording must be larger than the window'
    all_times = _log_times(read_bag(finished))
    ends = _chunk_ends(finished)
    offsets = set(range(size - 65536, size, 499))
    for end, _ in ends:  # at, just before and just after every chunk boundary
        offsets.update(o for o in (end - 1, end, end + 1) if size - 65536 <= o < size)
    for offset in sorted(offsets):
        cut = _cut(finished, tmp_path / 'cut.mcap', offset)
        whole = [last for end, last in ends if end <= offset]
        expected = all_times[all_times <= whole[-1]] if whole else all_times[:0]
        try:
            bag = read_bag(cut)
        except BagError as err:  # allowed only if no chunk was whole
            assert expected.size == 0, f'cut at {offset}: {err}'
            continue
        got = _log_times(bag)
        # every message before the damaged chunk, in order, nothing garbled; a cut in the
        # summary section (after every chunk) loses no message at all
        assert got[:expected.size].tolist() == expected.tolist(), f'cut at {offset}'
        assert got.tolist() == all_times[:got.size].tolist(), f'cut at {offset}'
        assert len(bag.damage) == 1 and 'broke off after byte' in bag.damage[0], offset
        # and the recovered file holds exactly what was read, with a summary
        recovered = recover(cut, tmp_path / 'recovered.mcap')
        assert recovered.message_count == got.size, f'cut at {offset}'
        with open(tmp_path / 'recovered.mcap', 'rb') as stream:
            statistics = make_reader(stream).get_summary().statistics
        assert statistics.message_count == got.size, f'cut at {offset}'
    print(f'\npower loss: {len(offsets)} cuts of {size} bytes, each read and recovered as '
          'far as its last whole chunk')


def _assert_valid_copy(out: Path, source_times: np.ndarray) -> None:
    """``out`` is indexed (summary, statistics, chunk indexes) and mcap's indexed reader
    and rosbags give the same messages as reading the damaged input did."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with open(out, 'rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == source_times.size
        assert summary.chunk_indexes
        times = [m.log_time for _, _, m in reader.iter_messages(log_time_order=True)]
    assert times == source_times.tolist()
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as bag:
        stamps = [bag.deserialize(raw, c.msgtype).header.stamp.sec
                  for c, _, raw in bag.messages()]
    assert len(stamps) == source_times.size
    assert read_bag(out).damage == []


@pytest.mark.parametrize('fraction', [0.3, 0.77, 0.999])
def test_recover_rewrites_cut_file_indexed_with_whole_messages(finished, tmp_path, fraction):
    cut = _cut(finished, tmp_path / 'cut.mcap', int(finished.stat().st_size * fraction))
    readable = _log_times(read_bag(cut))
    result = recover(cut, tmp_path / 'recovered.mcap')
    assert result.message_count == readable.size > 0
    assert result.damage is not None and 'broke off after byte' in result.damage
    _assert_valid_copy(tmp_path / 'recovered.mcap', readable)
    source, copy = read_bag(cut), read_bag(tmp_path / 'recovered.mcap')
    np.testing.assert_array_equal(copy.imu().angular_velocity, source.imu().angular_velocity)
    np.testing.assert_array_equal(copy.wrench().torque, source.wrench().torque)


def test_recover_of_killed_recording_keeps_the_flushed_chunks(tmp_path):
    path = tmp_path / 'killed.mcap'
    data = payloads(IMU_TYPE, 40, seed=5)
    writer = BagWriter(path, chunk_size=1 << 20)
    channel = writer.add_channel('/imu', IMU_TYPE)
    for k in range(40):
        writer.write(channel, data[k], k * MS, k * MS)
        if k % 10 == 9:
            writer.flush()
    killed = shutil.copy(path, tmp_path / 'as_killed.mcap')
    writer.close()
    result = recover(killed, tmp_path / 'recovered.mcap')
    assert result.messages == {'/imu': 40} and result.chunks == 4
    _assert_valid_copy(tmp_path / 'recovered.mcap', np.arange(40) * MS)


def test_recover_stops_at_a_bad_crc_chunk_keeping_those_before(finished, tmp_path):
    ends = _chunk_ends(finished)
    damaged = tmp_path / 'damaged.mcap'
    data = bytearray(finished.read_bytes())
    data[ends[3][0] - 20] ^= 0xFF  # inside the compressed records of the fourth chunk
    damaged.write_bytes(bytes(data))
    result = recover(damaged, tmp_path / 'recovered.mcap')
    all_times = _log_times(read_bag(finished))
    kept = all_times[all_times <= ends[2][1]]
    assert result.chunks == 3 and result.damage is not None
    _assert_valid_copy(tmp_path / 'recovered.mcap', kept)


def test_recover_of_intact_file_keeps_all_and_says_intact(finished, tmp_path):
    result = recover(finished, tmp_path / 'copy.mcap')
    assert result.damage is None and result.messages == {'/imu': COUNT, '/wrench': COUNT}
    assert 'the input was intact' in result.report()
    _assert_valid_copy(tmp_path / 'copy.mcap', _log_times(read_bag(finished)))


def test_recover_refuses_a_file_that_is_not_mcap(tmp_path):
    text = tmp_path / 'notes.mcap'
    text.write_text('not an mcap file at all')
    with pytest.raises(BagError, match='is not an MCAP file'):
        recover(text, tmp_path / 'out.mcap')


def test_recover_refuses_to_write_over_its_input(finished):
    with pytest.raises(BagError, match='is the input'):
        recover(finished, finished)


def test_msm_analyze_recover_writes_file_and_reports_kept(finished, tmp_path, capsys):
    cut = _cut(finished, tmp_path / 'cut.mcap', finished.stat().st_size // 2)
    out = tmp_path / 'fixed.mcap'
    assert analyze.main([str(cut), '--recover', str(out)]) == 0
    report = capsys.readouterr().out
    count = read_bag(out).topics['/imu'].count + read_bag(out).topics['/wrench'].count
    assert report.startswith(f'recovered {count} messages') and 'broke off' in report
    (tmp_path / 'notes.mcap').write_text('text')
    assert analyze.main([str(tmp_path / 'notes.mcap'), '--recover', str(out)]) == 2
    assert 'is not an MCAP file' in capsys.readouterr().err
