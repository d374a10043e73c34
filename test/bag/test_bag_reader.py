# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""read_bag decodes chunk by chunk and keeps only the decoded columns, with the same answer
as decoding every payload at once."""

from __future__ import annotations

import tracemalloc
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from msm_ros import compat
from msm_ros.bag import reader
from msm_ros.bag.cdr import IMU_TYPE, WRENCH_TYPE, Packed, decode_imu, decode_wrench_stamped
from msm_ros.bag.errors import UnknownSchemaError
from msm_ros.bag.reader import BATCH, read_bag
from msm_ros.bag.schema import schema_text
from support.bags import assert_same, payloads, write_bag


def chunk_count(path: Path) -> int:
    with open(path, 'rb') as stream:
        return len(make_reader(stream).get_summary().chunk_indexes)


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
@pytest.mark.parametrize('chunk_size', [700, 4096, 1 << 20], ids=['tiny', 'small', 'one'])
def test_chunkwise_decoding_equals_decoding_all_at_once(tmp_path, compression, chunk_size):
    imu, wrench = payloads(IMU_TYPE, 600, 1), payloads(WRENCH_TYPE, 450, 2)
    bag = write_bag(tmp_path / 'mixed.mcap', {'/imu': (IMU_TYPE, imu),
                                          '/wrench': (WRENCH_TYPE, wrench)}, chunk_size,
                compression)
    if chunk_size < 1 << 20:
        assert chunk_count(bag) > 10  # many chunks, each with both topics
    recording = read_bag(bag)
    assert_same(recording.imu(), decode_imu(imu))
    assert_same(recording.wrench(), decode_wrench_stamped(wrench))
    np.testing.assert_array_equal(recording.topics['/imu'].log_time_ns,
                                  np.arange(600) * 1_000_000)
    assert not recording.damage


def test_uniform_message_chunks_skip_the_walk_and_decode_same(tmp_path):
    # One topic, one frame_id, one byte order: every chunk is a table of equal records.
    imu = [m for m in payloads(IMU_TYPE, 2000, 3, frames=1) if m[1] == 1]  # little-endian
    assert len(set(map(len, imu))) == 1
    bag = write_bag(tmp_path / 'uniform.mcap', {'/imu': (IMU_TYPE, imu)}, 8192)
    with open(bag, 'rb') as stream:
        chunks = [r for r in compat.mcap_stream_reader(stream).records
                  if type(r).__name__ == 'Chunk']
    first, *rest = [stream.read(size) for stream, size in map(reader.get_chunk_data_stream,
                                                              chunks)]
    assert reader._uniform_records(first) is None  # it also holds the schema and channel
    for data in rest[:-1]:
        table, walk = reader._uniform_records(data), reader._walk_records(data)
        assert table is not None and table[2] == walk[2] == []
        np.testing.assert_array_equal(table[0], walk[0])
        np.testing.assert_array_equal(table[1], walk[1])
    assert_same(read_bag(bag).imu(), decode_imu(imu))


def test_messages_outside_chunks_decode_in_batches_the_same(tmp_path):
    imu = payloads(IMU_TYPE, BATCH + 37, 4)
    path = tmp_path / 'unchunked.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start(profile='ros2')
        schema = writer.register_schema(IMU_TYPE, 'ros2msg', schema_text(IMU_TYPE).encode())
        channel = writer.register_channel('/imu', 'cdr', schema)
        for k, data in enumerate(imu):
            writer.add_message(channel, k, data, k)
        writer.finish()
    assert chunk_count(path) == 0
    assert_same(read_bag(path).imu(), decode_imu(imu))


def test_cut_short_file_decodes_the_prefix_it_reads(tmp_path):
    imu = payloads(IMU_TYPE, 900, 5)
    bag = write_bag(tmp_path / 'full.mcap', {'/imu': (IMU_TYPE, imu)}, 2048)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(bag.read_bytes()[:bag.stat().st_size * 2 // 3])
    recording = read_bag(cut)  # no summary: the columns grow as chunks arrive
    series = recording.imu()
    assert recording.damage and 100 < series.stamp_ns.size < 900
    assert_same(series, decode_imu(imu[:series.stamp_ns.size]))


def test_malformed_message_fails_only_its_topic_with_its_index(tmp_path):
    imu, wrench = payloads(IMU_TYPE, 300, 6), payloads(WRENCH_TYPE, 300, 7)
    imu[211] = imu[211][:-8]  # one double short: not the CDR layout of Imu
    bag = write_bag(tmp_path / 'bad.mcap', {'/imu': (IMU_TYPE, imu),
                                        '/wrench': (WRENCH_TYPE, wrench)}, 1024)
    recording = read_bag(bag)
    assert not recording.damage
    with pytest.raises(UnknownSchemaError, match=r'message 211 \('):
        recording.imu()
    assert_same(recording.wrench(), decode_wrench_stamped(wrench))
    assert recording.topics['/imu'].count == 300


def test_decoder_sees_one_chunk_at_a_time_and_keeps_no_payload(tmp_path, monkeypatch):
    imu = payloads(IMU_TYPE, 3000, 8)
    bag = write_bag(tmp_path / 'imu.mcap', {'/imu': (IMU_TYPE, imu)}, 4096)
    per_chunk = 4096 // min(map(len, imu)) + 1
    batches = []

    def spy(packed: Packed):
        batches.append(packed.start.size)
        return decode_imu(packed)

    monkeypatch.setitem(reader._DECODERS, IMU_TYPE, spy)
    recording = read_bag(bag)
    assert sum(batches) == 3000 and len(batches) == chunk_count(bag)
    assert max(batches) <= per_chunk
    # What the bag keeps: numpy columns (no bytes object of any size).
    data = recording.topics['/imu']
    kept = [v for v in vars(data).values() if isinstance(v, (bytes, bytearray, list))]
    assert kept == []
    assert all(isinstance(getattr(data.series, f.name), (np.ndarray, tuple))
               for f in fields(data.series))


def test_peak_memory_of_reading_is_the_columns_plus_one_chunk(tmp_path):
    """tracemalloc counts numpy's buffers: the peak while reading, less what the bag keeps,
    stays within a few chunks whatever the bag's length, and what it keeps is the decoded
    arrays (10 doubles and 2 int64 per Imu), not the ≈ 330 raw bytes of each message."""
    overheads = []
    for count in (2000, 8000):
        imu = payloads(IMU_TYPE, count, 9, frames=4)
        bag = write_bag(tmp_path / f'imu_{count}.mcap', {'/imu': (IMU_TYPE, imu)}, 16384)
        del imu
        read_bag(bag)  # imports and caches are not the reading's memory
        tracemalloc.start()
        try:
            recording = read_bag(bag)
            kept, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        columns = sum(getattr(recording.imu(), f.name).nbytes
                      for f in fields(recording.imu()) if f.name != 'frame_ids')
        assert columns == count * (10 * 8 + 8)
        assert kept < columns + count * 8 + (256 << 10)  # + log times + small objects
        overheads.append(peak - kept)
    assert max(overheads) < 16 * 16384  # a few chunks (raw, decompressed, index arrays)
    assert overheads[1] < 1.5 * overheads[0] + (64 << 10)  # not growing with the bag
