# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled kernels' one source: numba at first use, or compiled ahead of time at install.

:func:`jit` is ``numba.njit(cache=True)``, or the function itself without numba or with
``MSM_NO_JIT=1``. A kernel given a ``signature`` is also built into ``msm_ros/_kernels`` by
``python -m msm_ros.jit`` (``make venv`` runs it): when that module matches the sources, the
nodes' float path calls it and numba is imported only when a kernel without one runs
(:func:`load`). Why, and the figures: docs/performance.md (Compiled kernels).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import json
import os
import subprocess
import sys
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any, TypeVar, cast, overload

__all__ = ['jit', 'parallel_range', 'compiled', 'load', 'ahead_of_time',
           'build', 'PARALLEL_LOCK']

_F = TypeVar('_F', bound=Callable[..., Any])
_PACKAGE = Path(__file__).resolve().parent
#: The ahead-of-time module (``_kernels.<abi>.so``) and the stamp of the sources it was built from.
_MODULE, _STAMP = '_kernels', '_kernels.json'
#: The modules whose kernels have a signature (imported by :func:`build`).
KERNEL_MODULES = ('msm_ros.law.metriplectic', 'msm_ros.physics.attitude',
                  'msm_ros.physics.kernels')

#: Held around every call of a ``parallel=True`` kernel: the work queue takes one at a time.
PARALLEL_LOCK = threading.Lock()
_LOAD_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class _Kernel:
    """One :func:`jit` function: its source, options, and what stands in for it until loaded."""

    function: Callable[..., Any]
    parallel: bool
    inline: bool
    signature: str | None
    standing: Any


_KERNELS: list[_Kernel] = []
_loaded = False  # numba's kernels are in place (or were never deferred)


def _off(name: str) -> bool:
    return os.environ.get(name, '') not in ('', '0')


@cache
def _numba() -> Any:
    """The numba module, or None when it is missing or ``MSM_NO_JIT=1`` (pure Python)."""
    if _off('MSM_NO_JIT'):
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


def _digest(relative: str) -> str:
    return hashlib.sha256((_PACKAGE / relative).read_bytes()).hexdigest()


@cache
def ahead_of_time() -> Any:
    """The ahead-of-time module, or None: not built, built from other sources, or turned off.

    Off with ``MSM_NO_JIT=1`` or ``MSM_AOT=0``. A stale module (a kernel's source edited since
    ``python -m msm_ros.jit``) is left alone with a warning: the kernels compile at first use.
    """
    if _off('MSM_NO_JIT') or os.environ.get('MSM_AOT', '') == '0':
        return None
    try:
        stamp = json.loads((_PACKAGE / _STAMP).read_text())
        if any(_digest(name) != digest for name, digest in stamp['sources'].items()):
            warnings.warn('msm_ros: the ahead-of-time kernels are older than their source; '
                          'they compile at first use (rebuild: python -m msm_ros.jit)',
                          RuntimeWarning, stacklevel=3)
            return None
        return importlib.import_module(f'msm_ros.{_MODULE}')
    except (OSError, ValueError, KeyError, ImportError):
        return None


def _deferred() -> bool:
    return not _loaded and ahead_of_time() is not None


def compiled() -> bool:
    """True when the kernels run compiled (ahead of time or by numba), without importing numba."""
    if _deferred():
        return importlib.util.find_spec('numba') is not None
    return _numba() is not None


@overload
def jit(function: _F, /) -> _F: ...


@overload
def jit(*, parallel: bool = ..., inline: bool = ..., signature: str | None = ...
        ) -> Callable[[_F], _F]: ...


def jit(function: _F | None = None, /, *, parallel: bool = False, inline: bool = False,
        signature: str | None = None) -> Any:
    """``numba.njit(cache=True)`` of ``function``, or ``function`` itself (the same source).

    The on-disk cache sits in ``__pycache__`` beside the source, or numba's user cache
    directory when that is read-only. ``parallel`` compiles ``prange`` loops to threads;
    ``inline`` puts the body into each compiled caller (numba's IR inlining: LLVM does not
    inline across cached functions, and a small helper's call cost its caller ~40 %).
    ``signature`` (numba's, e.g. ``'f8(f8[:], f8)'``): also compiled ahead of time, for the
    calls from Python; they must pass exactly these types.
    """
    if function is None:
        return lambda f: _register(f, parallel, inline, signature)
    return _register(function, parallel, inline, signature)


def _register(function: _F, parallel: bool, inline: bool, signature: str | None) -> _F:
    if _deferred():
        module = ahead_of_time()
        standing = getattr(module, function.__name__, None) if signature else None
        if standing is None:
            standing = functools.update_wrapper(_Loader(), function)
    else:
        standing = _compile(function, parallel, inline)
    _KERNELS.append(_Kernel(function, parallel, inline, signature, standing))
    return cast('_F', standing)


def _compile(function: _F, parallel: bool, inline: bool) -> _F:
    numba = _numba()
    if numba is None:
        return function
    compiled: _F = numba.njit(cache=True, nogil=True, parallel=parallel, error_model='numpy',
                              inline='always' if inline else 'never')(function)
    return compiled


class _Loader:
    """A kernel with no ahead-of-time twin, until numba is loaded: its first call loads it."""

    __name__: str

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        load()
        return _running(self)(*args, **kwargs)


def _running(standing: Any) -> Any:
    """What runs now for the kernel ``standing`` in for."""
    return next(_compile_once(k) for k in _KERNELS if k.standing is standing)


@cache
def _compile_once(kernel: _Kernel) -> Any:
    return _compile(kernel.function, kernel.parallel, kernel.inline)


def load() -> None:
    """Put numba's kernels in place of the ahead-of-time ones and the loaders (once).

    In every imported msm_ros module, so that compiled callers find compiled callees (numba
    resolves a kernel's globals when it compiles it): the same source, the same bits.
    """
    global _loaded
    with _LOAD_LOCK:
        if not _deferred():
            return
        numba = _numba()
        swap: dict[int, Any] = {id(k.standing): _compile_once(k) for k in _KERNELS}
        if numba is not None:
            swap[id(range)] = numba.prange
        for name, module in list(sys.modules.items()):
            if name == 'msm_ros' or name.startswith('msm_ros.'):
                names = vars(module)
                for key, value in list(names.items()):
                    if id(value) in swap:
                        names[key] = swap[id(value)]
        _loaded = True


def parallel_range() -> Any:
    """``numba.prange`` (the loop a ``parallel=True`` kernel splits across threads) or ``range``.

    A kernel module binds it to a global name, where numba looks it up when compiling.
    """
    numba = None if _deferred() else _numba()
    return range if numba is None else numba.prange


def build(directory: Path = _PACKAGE) -> Path:
    """Compile every kernel with a signature into ``directory/_kernels`` (numba's pycc); its path.

    The stamp beside it records the sources' SHA-256, so that an edited kernel is not run
    from a stale build. Needs numba and a C compiler; run in a fresh process (``main``).
    """
    if _deferred() or _numba() is None:
        raise RuntimeError('build needs numba and MSM_AOT=0 (python -m msm_ros.jit sets it)')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # pycc is pending deprecation: docs/performance.md
        pycc: Any = importlib.import_module('numba.pycc')
    compiler: Any = importlib.import_module('numba.pycc.compiler')
    for name in KERNEL_MODULES:
        importlib.import_module(name)
    kernels = [k for k in _KERNELS if k.signature]
    target = pycc.CC(_MODULE)
    target.output_dir = str(directory)
    for kernel in kernels:
        target.export(kernel.function.__name__, kernel.signature)(kernel.function)
    flags = compiler.Flags

    class _NumpyErrors(flags):  # type: ignore[misc,valid-type]  # numba's Flags, untyped
        """The jit's error model (x/0 is inf, not ZeroDivisionError): the same results."""

        def __init__(self, *args: Any) -> None:
            super().__init__(*args)
            self.error_model = 'numpy'

    compiler.Flags = _NumpyErrors
    try:
        target.compile()
    finally:
        compiler.Flags = flags
    sources = sorted({str(Path(sys.modules[k.function.__module__].__file__ or '').resolve()
                          .relative_to(_PACKAGE)) for k in _KERNELS} | {'jit.py'})
    stamp = {'numba': _numba().__version__, 'sources': {s: _digest(s) for s in sources}}
    (directory / _STAMP).write_text(json.dumps(stamp, indent=1) + '\n')
    return next(directory.glob(f'{_MODULE}.*.so'))


def main(argv: list[str] | None = None) -> int:
    """``python -m msm_ros.jit [--force]``: build the ahead-of-time kernels unless up to date."""
    force = '--force' in (sys.argv[1:] if argv is None else argv)
    if os.environ.get('MSM_AOT') != '0':  # this process checks; a fresh one builds
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)  # stale: about to be rebuilt
            fresh = ahead_of_time() is not None
        if fresh and not force:
            print('msm_ros: the ahead-of-time kernels are up to date')
            return 0
        if importlib.util.find_spec('numba') is None:
            print('msm_ros: numba is missing: no ahead-of-time kernels', file=sys.stderr)
            return 1
        os.environ['MSM_AOT'] = '0'  # the kernels' modules import as numba's
        return subprocess.call([sys.executable, '-m', 'msm_ros.jit', '--force'])
    print(f'msm_ros: kernels compiled ahead of time into {build()}')
    return 0


if __name__ == '__main__':  # the package's own module, whose registry the kernels fill
    from msm_ros.jit import main as _main
    sys.exit(_main())
