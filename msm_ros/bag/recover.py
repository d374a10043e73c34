# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Rewrite a truncated or damaged MCAP file into a valid, indexed one.

``msm_analyze IN --recover OUT`` does the job of the Go CLI's ``mcap recover``, which is not on
PyPI: :func:`recover` copies every record before the first that does not read whole into a new
chunked, indexed file with summary and statistics, times and sequences unchanged. Details:
docs/recording-analysis.md (Inside the bag package).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, cast

from mcap.records import Attachment, Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import Writer

from msm_ros.bag.errors import BagError, BagWriteError
from msm_ros.bag.writer import COMPRESSIONS

__all__ = ['Recovery', 'recover']


@dataclass
class Recovery:
    """What :func:`recover` kept.

    ``messages`` per topic, ``chunks`` read whole, and ``damage``, where and why the input broke off
    (None for an intact input).
    """

    source: Path
    output: Path
    messages: dict[str, int] = field(default_factory=dict)
    chunks: int = 0
    damage: str | None = None

    @property
    def message_count(self) -> int:
        """The number of messages kept."""
        return sum(self.messages.values())

    def report(self) -> str:
        """The recovery report.

        ``recovered <n> messages (<topic> <count>, …) from <in> into <out>`` and the damage, if any.
        """
        topics = ', '.join(f'{t} {n}' for t, n in sorted(self.messages.items())) or 'none'
        text = (f'recovered {self.message_count} messages ({topics}) in {self.chunks} chunks '
                f'from {self.source} into {self.output}')
        return text + (f'; {self.damage}' if self.damage else '; the input was intact')


class _Copy:
    """The output file while records are copied into it.

    With the input's ids mapped to the output's (schemas and channels are registered on first use).
    """

    def __init__(self, writer: Writer, recovery: Recovery) -> None:
        self.writer, self.recovery = writer, recovery
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.schema_ids: dict[int, int] = {}
        self.channel_ids: dict[int, int] = {}

    def record(self, record: object) -> None:
        if isinstance(record, Schema):
            self.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self.channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            self.message(record)
        elif isinstance(record, Metadata):
            self.writer.add_metadata(record.name, record.metadata)
        elif isinstance(record, Attachment):
            self.writer.add_attachment(record.create_time, record.log_time, record.name,
                                       record.media_type, record.data)

    def message(self, message: Message) -> None:
        channel_id = self.channel_ids.get(message.channel_id)
        if channel_id is None:
            channel_id = self._register(message.channel_id)
        self.writer.add_message(channel_id, message.log_time, message.data,
                                message.publish_time, message.sequence)
        topic = self.channels[message.channel_id].topic
        self.recovery.messages[topic] = self.recovery.messages.get(topic, 0) + 1

    def _register(self, input_id: int) -> int:
        channel = self.channels.get(input_id)
        if channel is None:
            raise ValueError(f'a message on channel {input_id}, which has no Channel record')
        schema_id = 0  # mcap: a channel without schema
        if channel.schema_id != 0:
            schema_id = self.schema_ids.get(channel.schema_id, 0)
            schema = self.schemas.get(channel.schema_id)
            if schema_id == 0 and schema is not None:
                schema_id = self.writer.register_schema(schema.name, schema.encoding,
                                                        schema.data)
                self.schema_ids[channel.schema_id] = schema_id
        self.channel_ids[input_id] = out = self.writer.register_channel(
            channel.topic, channel.message_encoding, schema_id, dict(channel.metadata))
        return out


def recover(source: str | os.PathLike[str], output: str | os.PathLike[str], *,
            compression: str = 'zstd', chunk_size: int = 1 << 20) -> Recovery:
    """Rewrite the MCAP file ``source`` into the new, indexed ``output``.

    ``output`` is a new ``.mcap`` file holding every complete message, indexed, with summary
    and statistics.

    Raises:
        BagError: ``source`` is not a file, is ``output`` itself, or does not start as an
            MCAP file (no magic and header).
        BagWriteError: ``output`` cannot be written.
        ValueError: ``compression`` is not one of :data:`COMPRESSIONS`.
    """
    source, output = Path(source), Path(output)
    if compression not in COMPRESSIONS:
        raise ValueError(f'compression must be one of {", ".join(COMPRESSIONS)}, '
                         f'got {compression!r}')
    if not source.is_file():
        raise BagError(f'no MCAP file at {source}')
    if output.exists() and output.resolve() == source.resolve():
        raise BagError(f'recover writes a new file: {output} is the input')
    recovery = Recovery(source, output)
    with open(source, 'rb') as stream:
        records = StreamReader(stream, emit_chunks=True, validate_crcs=True).records
        try:
            header = next(records)
        except Exception as err:
            raise BagError(f'{source} is not an MCAP file: {type(err).__name__}: {err}'
                           ) from err
        if not isinstance(header, Header):
            raise BagError(f'{source} is not an MCAP file: it starts with '
                           f'{type(header).__name__}, not a Header')
        try:
            out = open(output, 'wb')  # noqa: SIM115 - closed below
        except OSError as err:
            raise BagWriteError(f'cannot create recovered file {output}: '
                                f'{err.strerror or err}') from err
        try:
            writer = Writer(cast('IO[bytes]', out), chunk_size=chunk_size,
                            compression=COMPRESSIONS[compression])
            writer.start(profile=header.profile, library=header.library)
            _copy(records, stream, _Copy(writer, recovery), source)
            writer.finish()
        except OSError as err:
            raise BagWriteError(f'cannot write recovered file {output}: '
                                f'{err.strerror or err}') from err
        finally:
            out.close()
    return recovery


def _copy(records: object, stream: IO[bytes], copy: _Copy, source: Path) -> None:
    """Copy the records after the header.

    The first that does not read whole (or whose chunk fails its CRC) ends the copy and is reported
    in ``copy.recovery.damage``.
    """
    good = stream.tell()
    size = source.stat().st_size
    iterator = iter(cast('list[object]', records))
    while True:
        try:
            record = next(iterator)
            inner = breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) \
                else [record]
            for item in inner:
                copy.record(item)
        except StopIteration:
            return
        except OSError:
            raise  # writing the output failed
        except Exception as err:  # noqa: BLE001 - any decoding failure marks the break
            copy.recovery.damage = (f'{source} broke off after byte {good} of {size} '
                                    f'({type(err).__name__}: {err})')
            return
        if isinstance(record, Chunk):
            copy.recovery.chunks += 1
        good = stream.tell()
