# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""MCAP files as rosbag2's mcap storage plugin writes them, split like ``ros2 bag record``.

:class:`BagWriter` writes the serialized bytes received, one schema per type, channels with the
publishers' QoS; each file is finalized on close, and :meth:`BagWriter.flush` bounds what a
SIGKILL (with ``fsync``, a power cut) loses to the open chunk. Naming, splitting and loss:
docs/recording-analysis.md (Inside the bag package).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, NoReturn, TypeVar, cast

import yaml
from mcap.writer import CompressionType, Writer

from msm_ros.bag.errors import BagWriteError
from msm_ros.bag.schema import schema_text

__all__ = ['BagWriter', 'COMPRESSIONS']

COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}
_LIBRARY = 'msm_ros mcap_logger'
_T = TypeVar('_T')


class _DirectFile:
    """An unbuffered file for mcap's Writer.

    Each finished chunk reaches the OS at once, so it survives a SIGKILL (io.FileIO itself would be
    wrapped in a BufferedWriter). With ``fsync``, :meth:`flush` (mcap's ``Writer.flush``) and
    :meth:`close` also reach the disk.
    """

    def __init__(self, path: Path, *, fsync: bool = False) -> None:
        self._raw = open(path, 'wb', buffering=0)  # noqa: SIM115 - open until close()
        self._fsync = fsync

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self._raw.write(view):]
        return len(data)

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        if self._fsync:
            os.fsync(self._raw.fileno())

    def close(self) -> None:
        try:
            self.flush()
        finally:
            self._raw.close()


@dataclass
class _Channel:
    topic: str
    type_name: str
    metadata: dict[str, str]  # offered_qos_profiles, topic_type_hash
    count: int = 0


class BagWriter:
    """Write a recording; add channels with :meth:`add_channel`, messages with :meth:`write`.

    Args:
        output: a ``.mcap`` file or a bag directory (see the module docstring).
        compression: ``zstd``, ``lz4`` or ``none``.
        chunk_size: bytes of uncompressed messages per chunk.
        split_size: start a new file after this many bytes; 0 never.
        split_duration_ns: start a new file after this span of log_time; 0 never.
        fsync: :meth:`flush` and closing a file fsync it (power-loss safety, at the cost
            of one disk sync per flush).

    Raises:
        BagWriteError: the output cannot be created or written; the message names the path
            and the OS reason. After it, the writer refuses further messages and what it had
            written (complete chunks; whole files before a split) stays readable.
    """

    def __init__(self, output: str | os.PathLike[str], *, compression: str = 'zstd',
                 chunk_size: int = 1 << 20, split_size: int = 0,
                 split_duration_ns: int = 0, fsync: bool = False) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {", ".join(COMPRESSIONS)}, '
                             f'got {compression!r}')
        output = Path(output)
        self._compression = COMPRESSIONS[compression]
        self._chunk_size = int(chunk_size)
        self._split_size = int(split_size)
        self._split_ns = int(split_duration_ns)
        self._fsync = bool(fsync)
        self._directory = output.suffix != '.mcap'
        splitting = self._directory or self._split_size > 0 or self._split_ns > 0
        self._folder = output if self._directory else output.parent
        self._stem = output.name if self._directory else output.stem
        self._single = None if splitting else output
        self.paths: list[Path] = []
        self.start_ns: int | None = None  # log time span over all files, ns
        self.end_ns: int | None = None
        self.failed: BagWriteError | None = None
        self._channels: list[_Channel] = []
        self._schemas: dict[str, bytes] = {}
        self._writer: Writer | None = None
        self._stream: _DirectFile | None = None
        self._file_bytes = 0
        self._file_start_ns: int | None = None
        self._closed = False
        self._guard(self._open, 'create')

    # -- files ------------------------------------------------------------------------
    def _failure(self, err: OSError, what: str) -> BagWriteError:
        """Record the first write error; the stream is dropped, the file keeps its chunks."""
        path = self.paths[-1] if self.paths else self._folder
        reason = err.strerror or str(err)
        if err.filename and str(err.filename) != str(path):
            reason += f' ({err.filename})'
        self.failed = BagWriteError(f'cannot {what} bag file {path}: {reason}')
        self._abandon()
        return self.failed

    def _guard(self, action: Callable[[], _T], what: str) -> _T:
        try:
            return action()
        except OSError as err:
            raise self._failure(err, what) from err

    def _open(self) -> None:
        path = self._single or self._folder / f'{self._stem}_{len(self.paths)}.mcap'
        self.paths.append(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = _DirectFile(path, fsync=self._fsync)
        # mcap writes to any output that is neither a path nor a RawIOBase as given (write,
        # tell, flush): _DirectFile is such a stream without being an IO subclass
        self._writer = Writer(cast('IO[bytes]', self._stream), chunk_size=self._chunk_size,
                              compression=self._compression)
        self._writer.start(profile='ros2', library=_LIBRARY)
        self._file_bytes = 0
        self._file_start_ns = None
        schema_ids: dict[str, int] = {}
        for channel in self._channels:
            self._register(channel, schema_ids)
        self._schema_ids = schema_ids

    def _register(self, channel: _Channel, schema_ids: dict[str, int]) -> int:
        writer = self._writer
        if writer is None:
            self._refuse()
        if channel.type_name not in schema_ids:
            schema_ids[channel.type_name] = writer.register_schema(
                channel.type_name, 'ros2msg', self._schemas[channel.type_name])
        return writer.register_channel(channel.topic, 'cdr', schema_ids[channel.type_name],
                                       channel.metadata)

    def _finish_file(self) -> None:
        writer, stream = self._writer, self._stream
        if writer is not None and stream is not None:  # set and cleared together
            writer.finish()
            stream.close()
            self._writer = self._stream = None

    def _abandon(self) -> None:
        """After a write error: close the stream without finishing (that would fail too)."""
        self._writer = None
        if self._stream is not None:
            with contextlib.suppress(OSError):
                self._stream.close()
            self._stream = None

    # -- public -----------------------------------------------------------------------
    def add_channel(self, topic: str, type_name: str, *, offered_qos_yaml: str = '',
                    type_hash: str = '', schema: str | None = None) -> int:
        """Register ``topic`` of ``type_name`` (``pkg/msg/Type``); returns the channel id.

        ``offered_qos_yaml`` (:func:`msm_ros.bag.qos.offered_qos_yaml`) and ``type_hash``
        (``RIHS01_…``) go into the channel metadata as rosbag2 stores them; ``schema`` is the
        ros2msg text of a type not installed (default: :func:`schema_text`).
        """
        self._check()
        if type_name not in self._schemas:
            self._schemas[type_name] = (schema_text(type_name) if schema is None
                                        else schema).encode()
        channel = _Channel(topic, type_name, {'offered_qos_profiles': offered_qos_yaml,
                                              'topic_type_hash': type_hash})
        self._channels.append(channel)
        return self._guard(lambda: self._register(channel, self._schema_ids), 'write')

    def write(self, channel_id: int, data: bytes, log_time: int, publish_time: int) -> None:
        """Append one serialized message (CDR bytes); times in ns. The recording hot path."""
        if self._writer is None:
            self._refuse()
        if self._file_start_ns is None:
            self._file_start_ns = log_time
            if self.start_ns is None:
                self.start_ns = self.end_ns = log_time
        elif ((self._split_size and self._file_bytes >= self._split_size)
              or (self._split_ns and log_time - self._file_start_ns >= self._split_ns)):
            self._guard(self._split, 'write')
            self._file_start_ns = log_time
        try:
            self._writer.add_message(channel_id, log_time, data, publish_time)
        except OSError as err:
            raise self._failure(err, 'write') from err
        self._file_bytes += len(data) + 31  # record header + message fields
        self._channels[channel_id - 1].count += 1
        end, start = self.end_ns, self.start_ns  # both set with the first message, above
        if end is not None and log_time > end:
            self.end_ns = log_time
        elif start is not None and log_time < start:
            self.start_ns = log_time

    def flush(self) -> None:
        """Close the open chunk so that it is on disk whole.

        Fsyncs too if the writer was made with ``fsync``: a SIGKILL after it loses nothing
        written before it. Compression works per chunk: flushing more often than chunks fill
        costs compression ratio. A no-op when the chunk is empty, or once closed or failed.

        Raises:
            BagWriteError: the chunk cannot be written (the writer refuses messages after).
        """
        writer = self._writer
        if writer is not None:
            self._guard(writer.flush, 'write')

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {channel.topic: channel.count for channel in self._channels}

    @property
    def message_count(self) -> int:
        """The number of messages written so far."""
        return sum(channel.count for channel in self._channels)

    def _split(self) -> None:
        self._finish_file()
        self._open()

    def _check(self) -> None:
        if self.failed is not None:
            raise self.failed
        if self._closed:
            raise BagWriteError(f'bag {self.paths[-1]} is closed')

    def _refuse(self) -> NoReturn:
        """Raise why there is no open file: only a write error or :meth:`close` drops it."""
        self._check()
        raise BagWriteError(f'bag {self.paths[-1]} has no open file')

    def close(self) -> None:
        """Finalize the current file (and write metadata.yaml for a directory); idempotent."""
        if self._closed or self.failed is not None:
            self._closed = True
            return
        self._closed = True
        self._guard(self._finish_file, 'finish')
        if self._directory:
            self._guard(self._write_metadata, 'write metadata.yaml of')

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _write_metadata(self) -> None:
        """rosbag2's ``metadata.yaml`` (version 9) so rosbag2 tools open the directory."""
        start = self.start_ns or 0
        info = {'rosbag2_bagfile_information': {
            'version': 9, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': (self.end_ns or 0) - start},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.message_count,
            'topics_with_message_count': [{
                'topic_metadata': {'name': c.topic, 'type': c.type_name,
                                   'serialization_format': 'cdr',
                                   'offered_qos_profiles': c.metadata['offered_qos_profiles'],
                                   'type_description_hash': c.metadata['topic_type_hash']},
                'message_count': c.count} for c in self._channels],
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [p.name for p in self.paths],
            'files': [],
            'custom_data': {}, 'ros_distro': 'jazzy',
        }}
        (self._folder / 'metadata.yaml').write_text(yaml.safe_dump(info, sort_keys=False))
