"""Read recordings: files from ``msm_logger``, rosbag2 bag directories, bare ``.mcap`` files.

A bag directory is read through its ``metadata.yaml`` (``relative_file_paths``) or, without
one, as its ``*.mcap`` files in name order. Every file is scanned linearly with mcap's
stream reader, which needs no summary and checks the chunk CRCs, so a file cut short
(SIGKILL, disk full) or corrupted yields every message before the break;
:attr:`Bag.damage` says where it stopped.
Payloads stay as bytes until :meth:`Bag.imu` / :meth:`Bag.wrench` decode them vectorized.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import yaml
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from msm_ros.bag.cdr import (IMU_TYPE, WRENCH_TYPE, ImuSeries, WrenchSeries, decode_imu,
                             decode_wrench_stamped)
from msm_ros.bag.errors import BagError, MissingTopicError, UnknownSchemaError

__all__ = ['Bag', 'TopicData', 'read_bag', 'bag_files']

#: progress(bytes_read, bytes_total)
Progress = Callable[[int, int], None]


@dataclass
class TopicData:
    """One topic's messages: type, schema text, serialized payloads and log times (ns)."""

    topic: str
    type_name: str
    schema_encoding: str
    schema_text: str
    payloads: list[bytes] = field(default_factory=list)
    log_time_ns: list[int] = field(default_factory=list)


@dataclass
class Bag:
    """What was read from one recording."""

    paths: list[Path]
    topics: dict[str, TopicData]
    damage: list[str] = field(default_factory=list)
    profile: str = ''

    def topic(self, name: str, type_name: str) -> TopicData:
        """The topic ``name`` (with or without the leading ``/``), checked to be ``type_name``.

        Raises:
            MissingTopicError: no such topic in the bag.
            UnknownSchemaError: the topic has another type or a schema that is not ros2msg.
        """
        data = self.topics.get(name) or self.topics.get('/' + name.lstrip('/'))
        if data is None:
            raise MissingTopicError(f'topic {name!r} is not in {self.describe()}; it has '
                                    + (', '.join(sorted(self.topics)) or 'no topics'))
        if data.type_name != type_name:
            raise UnknownSchemaError(f'topic {data.topic} has type {data.type_name!r}, '
                                     f'expected {type_name}')
        if data.schema_encoding not in ('ros2msg', 'ros2idl'):
            raise UnknownSchemaError(f'topic {data.topic}: schema encoding '
                                     f'{data.schema_encoding!r} is not a ROS 2 one')
        return data

    def imu(self, name: str = '/imu') -> ImuSeries:
        return decode_imu(self.topic(name, IMU_TYPE).payloads)

    def wrench(self, name: str = '/wrench') -> WrenchSeries:
        return decode_wrench_stamped(self.topic(name, WRENCH_TYPE).payloads)

    def describe(self) -> str:
        return ', '.join(map(str, self.paths))


def bag_files(path: str | os.PathLike) -> list[Path]:
    """The MCAP files of a recording at ``path`` (file or bag directory), in order."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise BagError(f'no bag at {path}')
    metadata = path / 'metadata.yaml'
    if metadata.is_file():
        try:
            info = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
            names = info['relative_file_paths']
            storage = info.get('storage_identifier', 'mcap')
        except (yaml.YAMLError, KeyError, TypeError) as err:
            raise BagError(f'{metadata} is not rosbag2 metadata: {err}') from err
        if storage != 'mcap':
            raise BagError(f'{path} uses storage {storage!r}; only mcap is read')
        files = [path / Path(name).name for name in names]
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagError(f'{metadata} lists files that are missing: {", ".join(missing)}')
        return files
    files = sorted(path.glob('*.mcap'), key=_split_index)
    if not files:
        raise BagError(f'{path} has neither metadata.yaml nor .mcap files')
    return files


def _split_index(path: Path) -> tuple[str, int]:
    stem, _, number = path.stem.rpartition('_')
    return (stem, int(number)) if number.isdigit() else (path.stem, -1)


def read_bag(path: str | os.PathLike, topics: Iterable[str] | None = None,
             progress: Progress | None = None) -> Bag:
    """Read every message (of ``topics``, if given) from the recording at ``path``.

    Raises:
        BagError: not a bag, not an MCAP file, or not a single message readable. Damage
            after some messages is not an error: it is listed in :attr:`Bag.damage`.
    """
    files = bag_files(path)
    wanted = None if topics is None else {'/' + t.lstrip('/') for t in topics}
    bag = Bag(files, {})
    total = sum(f.stat().st_size for f in files)
    done = 0
    for file in files:
        _read_file(file, bag, wanted, progress, done, total)
        done += file.stat().st_size
    count = sum(len(t.payloads) for t in bag.topics.values())
    if bag.damage and count == 0:
        raise BagError('no message could be read: ' + '; '.join(bag.damage))
    return bag


def _read_file(file: Path, bag: Bag, wanted: set[str] | None, progress: Progress | None,
               offset: int, total: int) -> None:
    schemas: dict[int, Schema] = {}
    channels: dict[int, TopicData | None] = {}
    size = file.stat().st_size
    messages = 0
    last_time = None
    good = 0  # end of the last record read whole
    with open(file, 'rb') as stream:
        reader = StreamReader(stream, emit_chunks=False, validate_crcs=True)
        try:
            for index, record in enumerate(reader.records):
                if isinstance(record, Message):
                    data = channels.get(record.channel_id)
                    if data is not None:
                        data.payloads.append(record.data)
                        data.log_time_ns.append(record.log_time)
                    messages += 1
                    last_time = record.log_time
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = _channel(record, schemas, bag, wanted, file)
                elif hasattr(record, 'profile'):
                    bag.profile = record.profile
                good = stream.tell()
                if progress is not None and index % 4096 == 0:
                    progress(offset + good, total)
        except BagError:
            raise
        except Exception as err:  # noqa: BLE001 - any decoding failure marks the break
            bag.damage.append(
                f'{file}: read {messages} messages, then broke off after byte {good} of {size} '
                f'({type(err).__name__}: {err})' + ('' if last_time is None
                                          else f' (last log time {last_time} ns)'))
    if progress is not None:
        progress(offset + size, total)


def _channel(record: Channel, schemas: dict[int, Schema], bag: Bag, wanted: set[str] | None,
             file: Path) -> TopicData | None:
    if wanted is not None and record.topic not in wanted:
        return None
    schema = schemas.get(record.schema_id)
    if schema is None:
        raise UnknownSchemaError(f'{file}: channel {record.topic} has no schema '
                                 f'(id {record.schema_id})')
    existing = bag.topics.get(record.topic)
    if existing is not None:
        if existing.type_name != schema.name:
            raise UnknownSchemaError(f'{file}: topic {record.topic} changes type from '
                                     f'{existing.type_name} to {schema.name}')
        return existing
    data = TopicData(record.topic, schema.name, schema.encoding,
                     schema.data.decode('utf-8', 'replace'))
    bag.topics[record.topic] = data
    return data
