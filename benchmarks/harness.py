# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Shared pieces of the benchmarks: DDS isolation, executors, statistics, JSON result lines.

Every benchmark script prints exactly one line ``RESULT {json}`` on stdout; ``run_all.py``
collects those lines. Nothing here asserts timings: the figures are ratios measured in one run.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
EXECUTORS = ('single', 'events')


def isolate_dds() -> None:
    """A private ROS_DOMAIN_ID on localhost (as test/conftest.py), inherited by children."""
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(102, 200)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_STATIC_PEERS', None)


def make_executor(kind: str):
    """``single`` (rclpy SingleThreadedExecutor) or ``events`` (msm_ros.nodes.runtime's)."""
    if kind == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    if kind == 'events':
        from msm_ros.nodes.runtime import make_executor as events_executor
        return events_executor(events=True)
    raise ValueError(f'executor must be one of {EXECUTORS}, got {kind!r}')


def spawn(*argv: str) -> subprocess.Popen:
    """Start a child process (a benchmark role or an installed executable), output discarded."""
    return subprocess.Popen(list(argv), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def serve(node, kind: str = 'events') -> None:
    """Child-process body: spin ``node`` (rclpy initialized by the caller with runtime.init)
    until SIGINT/SIGTERM from the parent, then tear down."""
    from msm_ros.nodes import runtime
    runtime.run(node, events=kind == 'events')


def spin_while(executor, keep_going: Callable[[], bool], timeout: float) -> None:
    """Spin until ``keep_going()`` is false; raise TimeoutError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while keep_going():
        if time.monotonic() > deadline:
            raise TimeoutError(f'benchmark did not finish within {timeout} s')
        executor.spin_once(timeout_sec=0.1)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far, s (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def percentiles(samples_s: list[float] | np.ndarray) -> dict[str, float]:
    """p50 / p99 / max of latencies given in s, returned in ms."""
    ms = 1e3 * np.asarray(samples_s, dtype=float)
    return {'p50_ms': float(np.percentile(ms, 50)), 'p99_ms': float(np.percentile(ms, 99)),
            'max_ms': float(ms.max())}


def emit(name: str, **figures) -> None:
    """Print the one machine-readable result line of a benchmark."""
    print('RESULT ' + json.dumps({'benchmark': name, **figures}), flush=True)
