# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Read recordings: rosbag2 bag directories and bare ``.mcap`` and ``.db3`` files.

:func:`read_bag` returns a :class:`Bag` of decoded arrays (stamps and log times in ns, SI
units); a file cut short or corrupted yields every message before the break, and
:attr:`Bag.damage` says where it stopped. MCAP is scanned chunk by chunk, SQLite3 and compressed
bags go through rosbags. How, and what it costs: docs/recording-analysis.md (Inside the bag
package).
"""

from __future__ import annotations

import os
import struct
from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from io import BytesIO
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import numpy as np
import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, McapRecord, Message, Schema
from mcap.stream_reader import get_chunk_data_stream
from numpy.typing import NDArray

from msm_ros import compat
from msm_ros.bag.cdr import (
    IMU_TYPE,
    JOINT_STATE_TYPE,
    MAGNETIC_FIELD_TYPE,
    VECTOR3_STAMPED_TYPE,
    WRENCH_TYPE,
    ImuSeries,
    JointSeries,
    Packed,
    VectorSeries,
    WrenchSeries,
    decode_imu,
    decode_joint_state,
    decode_magnetic_field,
    decode_vector3_stamped,
    decode_wrench_stamped,
    gather,
)
from msm_ros.bag.errors import BagError, MissingTopicError, UnknownSchemaError

__all__ = ['Bag', 'TopicData', 'read_bag', 'bag_files', 'BATCH', 'STORAGES']

#: progress(bytes_read, bytes_total)
Progress = Callable[[int, int], None]
Series = ImuSeries | WrenchSeries | VectorSeries | JointSeries
_S = TypeVar('_S', ImuSeries, WrenchSeries, VectorSeries, JointSeries)
#: Messages outside chunks decoded together.
BATCH = 4096
_DECODERS: dict[str, Callable[..., Series]] = {IMU_TYPE: decode_imu,
                                               WRENCH_TYPE: decode_wrench_stamped,
                                               VECTOR3_STAMPED_TYPE: decode_vector3_stamped,
                                               MAGNETIC_FIELD_TYPE: decode_magnetic_field,
                                               JOINT_STATE_TYPE: decode_joint_state}
#: Series fields that are one value per topic, not per message (checked equal per block).
_CONSTANT_FIELDS = ('names',)
# A topic whose schema is one of these has CDR payloads of the type it names. '' is the
# SQLite3 storage of rosbag2 before Iron (schema version 3), which stores no definitions
# (the type name and serialization_format cdr say it all); MCAP Schema records have one.
_ROS2_SCHEMAS = ('ros2msg', 'ros2idl', '')
#: Storage identifiers (metadata.yaml) read, with their files' suffix.
STORAGES = {'mcap': '.mcap', 'sqlite3': '.db3'}
_RECORD = struct.Struct('<BQ')  # opcode, length: every record's header
# Message record after its header: channel_id u16, sequence u32, log_time u64,
# publish_time u64, then the payload.
_CHANNEL_AT, _LOG_TIME_AT, _PAYLOAD_AT = 9, 15, 31
_IN_CHUNK: dict[int, type[Schema] | type[Channel]] = {Opcode.SCHEMA: Schema,
                                                       Opcode.CHANNEL: Channel}


@dataclass
class TopicData:
    """One topic of a recording, decoded where its type is known.

    One topic: type, schema text and log times (ns); for Imu and WrenchStamped the decoded messages,
    ``series``, or ``error``, why they do not decode.
    """

    topic: str
    type_name: str
    schema_encoding: str
    schema_text: str
    log_time_ns: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, np.int64))
    series: Series | None = None
    error: UnknownSchemaError | None = None

    @property
    def count(self) -> int:
        """The number of messages read."""
        return int(self.log_time_ns.size)


@dataclass
class Bag:
    """What was read from one recording.

    ``topics`` the topics read (all, or those asked for), ``channels`` every topic in the files with
    its type, read or not.
    """

    paths: list[Path]
    topics: dict[str, TopicData]
    damage: list[str] = field(default_factory=list)
    profile: str = ''
    channels: dict[str, str] = field(default_factory=dict)
    storage: str = 'mcap'

    def topic(self, name: str, type_name: str, *, option: str = '') -> TopicData:
        """The topic ``name`` (with or without the leading ``/``), checked to be ``type_name``.

        The errors list the bag's topics with their types and point at those of ``type_name``, as
        ``did you mean <option> <topic>?`` (``option``: the command-line option that names the
        topic, if any).

        Raises:
            MissingTopicError: no such topic in the bag, or it was not read.
            UnknownSchemaError: the topic has another type or a schema that is not ros2msg.
        """
        key = name if name in self.topics or name in self.channels else '/' + name.lstrip('/')
        data = self.topics.get(key)
        if data is None and key in self.channels:
            raise MissingTopicError(f'topic {name!r} was not read from {self.describe()}: '
                                    'read_bag was given the topics '
                                    + (', '.join(sorted(self.topics)) or 'none'))
        if data is None:
            raise MissingTopicError(f'topic {name!r} is not in {self.describe()}; it has '
                                    + self._listing() + self._hint(type_name, option))
        if data.type_name != type_name:
            raise UnknownSchemaError(f'topic {data.topic} has type {data.type_name!r}, '
                                     f'expected {type_name}' + self._hint(type_name, option))
        if data.schema_encoding not in _ROS2_SCHEMAS:
            raise UnknownSchemaError(f'topic {data.topic}: schema encoding '
                                     f'{data.schema_encoding!r} is not a ROS 2 one')
        return data

    def _listing(self) -> str:
        return ', '.join(f'{topic} ({type_name or "no schema"})'
                         for topic, type_name in sorted(self.channels.items())) or 'no topics'

    def _hint(self, type_name: str, option: str) -> str:
        candidates = sorted(t for t, kind in self.channels.items() if kind == type_name)
        if not candidates:
            return f'; none is a {type_name}'
        prefix = option + ' ' if option else ''
        return '; did you mean ' + ' or '.join(prefix + t for t in candidates) + '?'

    def _series(self, name: str, type_name: str, option: str, kind: type[_S]) -> _S:
        data = self.topic(name, type_name, option=option)
        if data.error is not None:
            raise data.error
        series = data.series
        if not isinstance(series, kind):  # topic() checked the type: read_bag decoded it
            raise UnknownSchemaError(f'topic {data.topic} was not decoded as {type_name}')
        return series

    def imu(self, name: str = '/imu', *, option: str = '') -> ImuSeries:
        """The decoded sensor_msgs/Imu messages of ``name``.

        Raises:
            MissingTopicError, UnknownSchemaError: as :meth:`topic`, or a message that does
                not have the CDR layout of the type.
        """
        return self._series(name, IMU_TYPE, option, ImuSeries)

    def wrench(self, name: str = '/wrench', *, option: str = '') -> WrenchSeries:
        """The decoded geometry_msgs/WrenchStamped messages of ``name`` (raises as :meth:`imu`)."""
        return self._series(name, WRENCH_TYPE, option, WrenchSeries)

    def vectors(self, name: str, type_name: str, *, option: str = '') -> VectorSeries:
        """The decoded Vector3Stamped or MagneticField messages of ``name``.

        (raises as :meth:`imu`).
        """
        return self._series(name, type_name, option, VectorSeries)

    def joints(self, name: str, *, option: str = '') -> JointSeries:
        """The decoded sensor_msgs/JointState messages of ``name`` (raises as :meth:`imu`)."""
        return self._series(name, JOINT_STATE_TYPE, option, JointSeries)

    def describe(self) -> str:
        """The recording's files, for messages."""
        return ', '.join(map(str, self.paths))


def bag_files(path: str | os.PathLike[str]) -> list[Path]:
    """The storage files of a recording at ``path``, in order.

    ``path`` is a ``.mcap`` or ``.db3`` file or a bag directory.
    """
    return _layout(path).files


class _Layout(NamedTuple):
    storage: str  # a key of STORAGES
    files: list[Path]
    metadata: bool  # a directory with metadata.yaml
    compressed: bool  # rosbag2's compression_mode file or message (zstd)


def _layout(path: str | os.PathLike[str]) -> _Layout:
    """How the recording at ``path`` is stored."""
    path = Path(path)
    if path.is_file():
        return _Layout('sqlite3' if path.suffix == STORAGES['sqlite3'] else 'mcap', [path],
                       False, False)
    if not path.is_dir():
        raise BagError(f'no bag at {path}')
    metadata = path / 'metadata.yaml'
    if metadata.is_file():
        try:
            info = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
            names = info['relative_file_paths']
            storage = info.get('storage_identifier', 'mcap')
            compression = str(info.get('compression_mode') or 'none').lower()
        except (yaml.YAMLError, KeyError, TypeError) as err:
            raise BagError(f'{metadata} is not rosbag2 metadata: {err}') from err
        if storage not in STORAGES:
            raise BagError(f'{path} uses storage {storage!r}; only '
                           f'{" and ".join(STORAGES)} are read')
        files = [path / Path(name).name for name in names]
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagError(f'{metadata} lists files that are missing: {", ".join(missing)}')
        return _Layout(storage, files, True, compression in ('file', 'message'))
    for storage, suffix in STORAGES.items():
        files = sorted(path.glob('*' + suffix), key=_split_index)
        if files:
            return _Layout(storage, files, False, False)
    raise BagError(f'{path} has neither metadata.yaml nor '
                   + ' nor '.join(suffix for suffix in STORAGES.values()) + ' files')


def _split_index(path: Path) -> tuple[str, int]:
    stem, _, number = path.stem.rpartition('_')
    return (stem, int(number)) if number.isdigit() else (path.stem, -1)


def read_bag(path: str | os.PathLike[str], *, topics: Iterable[str] | None = None,
             progress: Progress | None = None) -> Bag:
    """Read every message (of ``topics``, if given) from the recording at ``path``.

    ``progress(bytes_read, bytes_total)`` is called as the files are read.

    Raises:
        BagError: not a bag, not an MCAP file or SQLite3 database, or not a single message
            readable. Damage after some messages is not an error: it is listed in
            :attr:`Bag.damage`.
    """
    layout = _layout(path)
    wanted = None if topics is None else {'/' + t.lstrip('/') for t in topics}
    bag = Bag(layout.files, {}, storage=layout.storage)
    sizes = [f.stat().st_size for f in layout.files]
    total, done = sum(sizes), 0
    if layout.storage == 'sqlite3' or layout.compressed:
        collect = _Collector(bag, wanted)
        sources = ([(Path(path), layout.files, total)] if layout.metadata
                   else [(f, [f], size) for f, size in zip(layout.files, sizes, strict=True)])
        for source, files, size in sources:
            _read_rosbag2(source, files, collect, progress, done, size, total)
            done += size
    else:
        collect = _Collector(bag, wanted, _expected_counts(layout.files))
        for file, size in zip(layout.files, sizes, strict=True):
            _FileScan(file, collect).run(progress, done, total)
            done += size
    collect.finish()
    if bag.damage and sum(t.count for t in bag.topics.values()) == 0:
        raise BagError('no message could be read: ' + '; '.join(bag.damage))
    return bag


class _Collector:
    """The topics of one recording while it is read.

    Every channel's type in ``bag``, and the :class:`_Columns` of those ``wanted`` (all if None).
    """

    def __init__(self, bag: Bag, wanted: set[str] | None,
                 expected: Mapping[str, int] | None = None) -> None:
        self.bag, self.wanted = bag, wanted
        self.expected: Counter[str] = Counter(expected or {})
        self.columns: dict[str, _Columns] = {}

    def topic(self, where: Path, topic: str, type_name: str, encoding: str,
              text: str) -> _Columns | None:
        """A channel of ``topic`` seen in file ``where``: its columns if it is read."""
        known = self.bag.channels.setdefault(topic, type_name)
        if not self.reads(topic):
            return None
        if known != type_name:
            raise UnknownSchemaError(f'{where}: topic {topic} changes type from {known} to '
                                     f'{type_name}')
        existing = self.columns.get(topic)
        if existing is not None:
            return existing
        data = TopicData(topic, type_name, encoding, text)
        self.bag.topics[topic] = data
        self.columns[topic] = columns = _Columns(data, self.expected[topic])
        return columns

    def reads(self, topic: str) -> bool:
        return self.wanted is None or topic in self.wanted

    def finish(self) -> None:
        for topic in self.columns.values():
            topic.finish()


#: rosbags' MessageDefinitionFormat names → schema encodings (NONE: none stored).
_DEFINITION_ENCODING = {'MSG': 'ros2msg', 'IDL': 'ros2idl', 'NONE': ''}


def _read_rosbag2(source: Path, files: list[Path], collect: _Collector,
                  progress: Progress | None, offset: int, size: int, total: int) -> None:
    """Read through rosbags' Reader (SQLite3 storage, or rosbag2's compression).

    ``source`` is a bag directory with metadata.yaml (split files, file or message compression)
    or one ``.db3`` file, ``files`` its storage files, ``size`` their bytes for ``progress``.
    """
    from rosbags.rosbag2 import Reader, ReaderError
    collect.bag.damage.extend(_unmerged_logs(files))
    try:
        reader = Reader(source)
        reader.open()
    except (ReaderError, OSError) as err:
        raise BagError(f'{source} is not a readable rosbag2 bag: {err}') from err
    count, last_time = 0, None
    try:
        read: dict[int, _Columns] = {}
        for connection in reader.connections:
            collect.expected[connection.topic] += connection.msgcount
        for connection in reader.connections:
            columns = collect.topic(source, connection.topic, connection.msgtype,
                                    _DEFINITION_ENCODING[connection.msgdef.format.name],
                                    connection.msgdef.data)
            if columns is not None:
                read[connection.id] = columns
        messages = max(reader.message_count, 1)
        if read:
            try:
                for connection, log_time, data in reader.messages(
                        [c for c in reader.connections if c.id in read]):
                    read[connection.id].add_message(data, log_time)
                    count += 1
                    last_time = log_time
                    if progress is not None and count % 4096 == 0:
                        progress(offset + size * min(count, messages) // messages, total)
            except Exception as err:  # noqa: BLE001 - a page SQLite cannot read ends the scan
                collect.bag.damage.append(
                    f'{source}: read {count} messages, then broke off ({type(err).__name__}: '
                    f'{err})' + ('' if last_time is None else f' (last log time {last_time} ns)'))
    finally:
        reader.close()
    if progress is not None:
        progress(offset + size, total)


def _unmerged_logs(files: list[Path]) -> list[str]:
    """Damage notes for databases with a write-ahead log beside them.

    rosbag2's ``resilient`` preset records in WAL mode, and a recorder that did not close the
    database (killed, crashed) leaves its last messages in ``<file>-wal``, which rosbags (opening
    the database immutable, read-only) does not read.
    """
    notes = []
    for file in files:
        log = file.with_name(file.name + '-wal')
        if file.suffix == STORAGES['sqlite3'] and log.is_file() and log.stat().st_size:
            notes.append(f'{log}: {log.stat().st_size} bytes of write-ahead log are not read '
                         f'(the recorder did not close {file.name}; `sqlite3 {file} '
                         '"PRAGMA wal_checkpoint"` merges them into it)')
    return notes


class _Columns:
    """One topic while it is read.

    Log times and decoded fields in arrays preallocated to the summary's message count and grown in
    place (realloc, no copy of what is there).
    """

    def __init__(self, data: TopicData, expected: int) -> None:
        self.data = data
        self.decoder = (_DECODERS.get(data.type_name)
                        if data.schema_encoding in _ROS2_SCHEMAS else None)
        self.count = 0
        self.capacity = expected
        self.arrays: dict[str, NDArray[Any]] = {'log_time_ns': np.empty(expected, np.int64)}
        self.frames: set[str] = set()
        self.constants: dict[str, Any] = {}
        self.kind: type | None = None
        self.pending: list[bytes] = []  # messages outside chunks, not yet decoded
        self.pending_times: list[int] = []

    def add(self, buffer: bytes, start: NDArray[np.int64], length: NDArray[np.int64],
            log_time: NDArray[np.int64]) -> None:
        """Messages at ``buffer[start:start + length]`` (a chunk's), in order."""
        self.flush()
        self._decode(Packed(buffer, start, length, self.count), log_time)

    def add_message(self, data: bytes, log_time: int) -> None:
        self.pending.append(data)
        self.pending_times.append(log_time)
        if len(self.pending) >= BATCH:
            self.flush()

    def flush(self) -> None:
        if self.pending:
            packed = Packed.of(self.pending, self.count)
            times = np.array(self.pending_times, dtype=np.int64)
            self.pending, self.pending_times = [], []
            self._decode(packed, times)

    def _decode(self, packed: Packed, log_time: NDArray[np.int64]) -> None:
        columns = {'log_time_ns': log_time}
        if self.decoder is not None and self.data.error is None:
            try:
                series = self.decoder(packed)
                self._constants(series, packed.first)
            except UnknownSchemaError as err:  # the topic does not decode: say so when asked
                self.data.error = err
                self.arrays = {'log_time_ns': self.arrays['log_time_ns']}
            else:
                self.kind = type(series)
                self.frames.update(series.frame_ids)
                columns.update((f.name, getattr(series, f.name)) for f in fields(series)
                               if f.name != 'frame_ids' and f.name not in _CONSTANT_FIELDS)
        end = self.count + log_time.size
        if end > self.capacity:
            self._resize(max(end, self.capacity * 3 // 2))
        for name, values in columns.items():
            if name not in self.arrays:
                self.arrays[name] = np.empty((self.capacity, *values.shape[1:]), values.dtype)
            self.arrays[name][self.count:end] = values
        self.count = end

    def _constants(self, series: Series, first: int) -> None:
        for name in _CONSTANT_FIELDS:
            value = getattr(series, name, None)
            if value is None or not series.stamp_ns.size:
                continue
            known = self.constants.setdefault(name, value)
            if known != value:
                raise UnknownSchemaError(f'{self.data.topic}: {name} change from '
                                         f'{list(known)} to {list(value)} at message {first}')

    def _resize(self, capacity: int) -> None:
        for array in self.arrays.values():  # no views of them exist
            array.resize((capacity, *array.shape[1:]), refcheck=False)
        self.capacity = capacity

    def finish(self) -> None:
        """Trim the arrays to the messages read and hand them to :class:`TopicData`."""
        self.flush()
        self._resize(self.count)
        self.data.log_time_ns = self.arrays.pop('log_time_ns')
        if self.decoder is None or self.data.error is not None:
            return
        if self.kind is None:
            self.data.series = self.decoder([])
        else:
            self.data.series = self.kind(**self.arrays, **self.constants,
                                         frame_ids=tuple(sorted(self.frames)))
        self.arrays = {}


def _expected_counts(files: list[Path]) -> Counter[str]:
    """Messages per topic in the files' summaries: the columns' initial capacity.

    A file without a readable summary (cut short, say) adds nothing; the columns grow then.
    """
    counts: Counter[str] = Counter()
    for file in files:
        try:
            with open(file, 'rb') as stream:
                summary = make_reader(stream).get_summary()
        except Exception:  # noqa: BLE001 - only a hint; the scan reports real damage
            continue
        if summary is not None and summary.statistics is not None:
            for channel_id, count in summary.statistics.channel_message_counts.items():
                if channel_id in summary.channels:
                    counts[summary.channels[channel_id].topic] += count
    return counts


def _uniform_records(data: bytes) -> tuple[NDArray[np.int64], NDArray[np.int64],
                                           list[tuple[int, int, int]]] | None:
    """The records of the usual chunk found without :func:`_walk_records`.

    :func:`_walk_records` of the usual chunk, one topic with messages of one size, without the walk:
    if each stride-th byte starts a Message record of the first one's length, those are the records.
    None for any other chunk.
    """
    if len(data) < _RECORD.size:
        return None
    opcode, length = _RECORD.unpack_from(data)
    stride = _RECORD.size + length
    if opcode != Opcode.MESSAGE or len(data) % stride:
        return None
    table = np.frombuffer(data, np.uint8).reshape(-1, stride)
    if not ((table[:, 0] == opcode).all() and (table[:, 1:9] == table[0, 1:9]).all()):
        return None
    count = len(data) // stride
    return (np.arange(count, dtype=np.int64) * stride, np.full(count, length, dtype=np.int64),
            [])


def _walk_records(data: bytes) -> tuple[NDArray[np.int64], NDArray[np.int64],
                                        list[tuple[int, int, int]]]:
    """Walk a chunk's records over their 9-byte headers.

    Start and length of each Message record in a chunk's records, and the other records as (opcode,
    start, length), by a walk over the records' 9-byte headers.
    """
    starts, lengths, others = [], [], []
    at = 0
    while at < len(data):
        opcode, length = _RECORD.unpack_from(data, at)
        if opcode == Opcode.MESSAGE:
            starts.append(at)
            lengths.append(length)
        else:
            others.append((opcode, at, length))
        at += _RECORD.size + length
    if at != len(data):
        raise ValueError(f'the last record of a chunk runs {at - len(data)} bytes past its end')
    return np.array(starts, dtype=np.int64), np.array(lengths, dtype=np.int64), others


class _FileScan:
    """One MCAP file read linearly into the recording's topics."""

    def __init__(self, file: Path, collect: _Collector) -> None:
        self.file, self.collect, self.bag = file, collect, collect.bag
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, _Columns | None] = {}
        self.messages = 0
        self.last_time: int | None = None

    def run(self, progress: Progress | None, offset: int, total: int) -> None:
        size = self.file.stat().st_size
        good = 0  # end of the last record read whole
        with open(self.file, 'rb') as stream:
            reader = compat.mcap_stream_reader(stream, validate_crcs=True)
            try:
                for index, record in enumerate(reader.records):
                    if isinstance(record, Chunk):
                        self.chunk(record)
                    elif isinstance(record, Message):
                        self.message(record)
                    else:
                        self.record(record)
                    good = stream.tell()
                    if progress is not None and (index % 4096 == 0
                                                 or isinstance(record, Chunk)):
                        progress(offset + good, total)
            except BagError:
                raise
            except Exception as err:  # noqa: BLE001 - any decoding failure marks the break
                self.bag.damage.append(
                    f'{self.file}: read {self.messages} messages, then broke off after byte '
                    f'{good} of {size} ({type(err).__name__}: {err})'
                    + ('' if self.last_time is None
                       else f' (last log time {self.last_time} ns)'))
        if progress is not None:
            progress(offset + size, total)

    def record(self, record: McapRecord) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = self.channel(record)
        elif hasattr(record, 'profile'):
            self.bag.profile = record.profile

    def message(self, record: Message) -> None:
        topic = self.channels.get(record.channel_id)
        if topic is not None:
            topic.add_message(record.data, record.log_time)
        self.messages += 1
        self.last_time = record.log_time

    def chunk(self, chunk: Chunk) -> None:
        """A chunk's messages, decoded per topic from the decompressed chunk (CRC checked)."""
        stream, size = get_chunk_data_stream(chunk, validate_crc=True)
        data = stream.read(size)
        starts, lengths, others = _uniform_records(data) or _walk_records(data)
        for opcode, at, length in others:
            if opcode in _IN_CHUNK:
                content = data[at + _RECORD.size:at + _RECORD.size + length]
                self.record(_IN_CHUNK[opcode].read(ReadDataStream(BytesIO(content))))
        if starts.size == 0:
            return
        if np.any(lengths < _PAYLOAD_AT - _RECORD.size):
            raise ValueError('a Message record is shorter than its fields')
        channel = gather(data, starts + _CHANNEL_AT, '<u2')[:, 0]
        log_time = gather(data, starts + _LOG_TIME_AT, '<u8')[:, 0].astype(np.int64)
        ids = np.unique(channel)
        for channel_id in ids.tolist():
            topic = self.channels.get(channel_id)
            if topic is None:
                continue
            rows = slice(None) if ids.size == 1 else np.flatnonzero(channel == channel_id)
            topic.add(data, starts[rows] + _PAYLOAD_AT,
                      lengths[rows] - (_PAYLOAD_AT - _RECORD.size), log_time[rows])
        self.messages += starts.size
        self.last_time = int(log_time[-1])

    def channel(self, record: Channel) -> _Columns | None:
        schema = self.schemas.get(record.schema_id)
        if schema is None:
            if self.collect.reads(record.topic):
                raise UnknownSchemaError(f'{self.file}: channel {record.topic} has no schema '
                                         f'(id {record.schema_id})')
            self.bag.channels.setdefault(record.topic, '')
            return None
        return self.collect.topic(self.file, record.topic, schema.name, schema.encoding,
                                  schema.data.decode('utf-8', 'replace'))
