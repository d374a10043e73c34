# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The third-party internals msm_ros relies on, in one place, each with a public-API fallback.

mcap's private ``StreamReader._read_record`` hook (:func:`mcap_stream_reader`, checked once by
:func:`mcap_hook_works`) and rclpy's experimental EventsExecutor
(:func:`events_executor_factory`); numba's ``njit`` for the compiled kernels (:func:`jit`, the
function itself without numba or with ``MSM_NO_JIT=1``). None of mcap, rclpy or numba is imported
with this module. Details: docs/recording-analysis.md (Inside the bag package), docs/performance.md.
"""

from __future__ import annotations

import inspect
import os
import threading
from collections.abc import Callable
from fractions import Fraction
from functools import cache
from io import BytesIO
from typing import IO, Any, TypeVar, cast, overload

__all__ = ['mcap_stream_reader', 'mcap_hook_works', 'index_skipping_reader_type',
           'events_executor_factory', 'jit', 'parallel_range', 'compiled', 'PARALLEL_LOCK',
           'fused_multiply_add']

_F = TypeVar('_F', bound=Callable[..., Any])


@cache
def _numba() -> Any:
    """The numba module, or None when it is missing or ``MSM_NO_JIT=1`` (pure Python)."""
    if os.environ.get('MSM_NO_JIT', '') not in ('', '0'):
        return None
    try:
        import numba
    except ImportError:
        return None
    if 'NUMBA_THREADING_LAYER' not in os.environ:
        # numba's own work queue: fork-safe (a sweep's process pool forks after a batch ran
        # inline; the wheels' GNU OpenMP aborts then); not thread-safe: callers lock
        config: Any = numba.config
        config.THREADING_LAYER = 'workqueue'
    return numba


#: Held around every call of a ``parallel=True`` kernel: the work queue takes one at a time.
PARALLEL_LOCK = threading.Lock()


def compiled() -> bool:
    """True when :func:`jit` compiles (numba present, ``MSM_NO_JIT`` unset)."""
    return _numba() is not None


@overload
def jit(function: _F, /) -> _F: ...


@overload
def jit(*, parallel: bool = ..., inline: bool = ...) -> Callable[[_F], _F]: ...


def jit(function: _F | None = None, /, *, parallel: bool = False, inline: bool = False) -> Any:
    """``numba.njit(cache=True)`` of ``function``, or ``function`` itself (the same source).

    The on-disk cache sits in ``__pycache__`` beside the source, or numba's user cache
    directory when that is read-only. ``parallel`` compiles ``prange`` loops to threads;
    ``inline`` puts the body into each compiled caller (numba's IR inlining: LLVM does not
    inline across cached functions, and a small helper's call cost its caller ~40 %).
    """
    if function is None:
        return lambda f: _compile(f, parallel, inline)
    return _compile(function, parallel, inline)


def _compile(function: _F, parallel: bool, inline: bool) -> _F:
    numba = _numba()
    if numba is None:
        return function
    compiled: _F = numba.njit(cache=True, nogil=True, parallel=parallel, error_model='numpy',
                              inline='always' if inline else 'never')(function)
    return compiled


def parallel_range() -> Any:
    """``numba.prange`` (the loop a ``parallel=True`` kernel splits across threads) or ``range``.

    A kernel module binds it to a global name, where numba looks it up when compiling.
    """
    numba = _numba()
    return range if numba is None else numba.prange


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


def _fma(a: float, b: float, c: float) -> float:
    """a·b + c rounded once (exact rationals: the interpreted fallback)."""
    return float(Fraction(a) * Fraction(b) + Fraction(c))


@cache
def fused_multiply_add() -> Callable[[float, float, float], float]:
    """fma(a, b, c) = a·b + c rounded once, for compiled kernels (LLVM's ``llvm.fma.f64``).

    What numpy's matmul (OpenBLAS) computes for its sums; Python 3.11 has no ``math.fma``,
    so without numba the exact-rational :func:`_fma` (the same bits, slowly).
    """
    numba = _numba()
    if numba is None:
        return _fma
    from llvmlite import ir  # type: ignore[import-untyped]
    from numba.core import cgutils
    from numba.core.extending import intrinsic

    double = ir.DoubleType()

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:  # noqa: ARG001
        function = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
            builder.module, ir.FunctionType(double, [double] * 3), 'llvm.fma.f64')
        return builder.call(function, args)

    def fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:  # noqa: ARG001
        return numba.types.float64(numba.types.float64, numba.types.float64,
                                   numba.types.float64), codegen

    return cast('Callable[[float, float, float], float]', intrinsic(fma))
