# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The third-party internals msm_ros relies on, in one place, each with a public-API fallback.

mcap's private ``StreamReader._read_record`` hook (:func:`mcap_stream_reader`, checked once by
:func:`mcap_hook_works`) and rclpy's experimental EventsExecutor
(:func:`events_executor_factory`); numba's is :mod:`msm_ros.jit`. Neither mcap nor rclpy is
imported with this module. Details: docs/recording-analysis.md (Inside the bag package).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from functools import cache
from io import BytesIO
from typing import IO, Any

__all__ = ['mcap_stream_reader', 'mcap_hook_works', 'index_skipping_reader_type',
           'events_executor_factory']

@cache
def index_skipping_reader_type() -> type:
    """Mcap's ``StreamReader`` with ``_read_record`` overridden to skip Message Index records.

    It reads their bytes through the reader's own stream (so the data-section CRC still sees them)
    and yields nothing for them.
    """
    from mcap.opcode import Opcode
    from mcap.stream_reader import StreamReader

    class IndexSkippingReader(StreamReader):
        def _read_record(self, opcode: int, length: int) -> Any:
            if opcode == Opcode.MESSAGE_INDEX:
                self._stream.read(length)
                return None
            return super()._read_record(opcode, length)

    return IndexSkippingReader


def _probe_file() -> bytes:
    """A small chunked MCAP file.

    Schema, channel, messages in two chunks, each chunk followed by its Message Index records, and a
    summary.
    """
    from mcap.writer import Writer
    out = BytesIO()
    writer = Writer(out, chunk_size=64)
    writer.start(profile='ros2')
    schema = writer.register_schema('probe/msg/Probe', 'ros2msg', b'uint8 x\n')
    channel = writer.register_channel('/probe', 'cdr', schema)
    for k in range(8):
        writer.add_message(channel, k, bytes(16 + k), k)
    writer.finish()
    return out.getvalue()


def mcap_hook_works(reader_type: type | None = None) -> bool:
    """Whether ``reader_type`` skips exactly mcap's Message Index records.

    Whether ``reader_type`` (default: :func:`index_skipping_reader_type`) has mcap's private hook
    with the expected signature and, on a probe file, yields exactly the records of mcap's plain
    reader less the Message Index ones (there are some).
    """
    from mcap.records import MessageIndex
    from mcap.stream_reader import StreamReader
    reader_type = reader_type or index_skipping_reader_type()
    hook = getattr(StreamReader, '_read_record', None)
    if hook is None or list(inspect.signature(hook).parameters) != ['self', 'opcode',
                                                                     'length']:
        return False
    data = _probe_file()
    try:
        plain = list(StreamReader(BytesIO(data), emit_chunks=True, validate_crcs=True).records)
        skipping = list(reader_type(BytesIO(data), emit_chunks=True,
                                    validate_crcs=True).records)
    except Exception:  # noqa: BLE001 - any failure means: do not use the hook
        return False
    expected = [r for r in plain if not isinstance(r, MessageIndex)]
    return len(expected) < len(plain) and skipping == expected


@cache
def _hook_usable() -> bool:
    return mcap_hook_works()


def mcap_stream_reader(stream: IO[bytes], *, validate_crcs: bool = True) -> Any:
    """A stream reader of ``stream`` yielding chunks whole (``emit_chunks``).

    The index-skipping one if :func:`mcap_hook_works` (checked once per process), else mcap's plain
    ``StreamReader``, whose Message Index records the caller ignores.
    """
    from mcap.stream_reader import StreamReader
    reader_type = index_skipping_reader_type() if _hook_usable() else StreamReader
    return reader_type(stream, emit_chunks=True, validate_crcs=validate_crcs)


def events_executor_factory() -> Callable[..., Any] | None:
    """Rclpy's experimental ``EventsExecutor``, or None if this rclpy has none.

    Rclpy's experimental ``EventsExecutor`` (called as ``EventsExecutor(context=None)``, it returns
    an Executor), or None if this rclpy has no ``rclpy.experimental.events_executor`` (imported
    here, on call).
    """
    try:
        from rclpy.experimental.events_executor import EventsExecutor
    except ImportError:
        return None
    return EventsExecutor
