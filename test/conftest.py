# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures. DDS isolation: one random ROS_DOMAIN_ID per test run, localhost only.

Set at import, before any test imports rclpy, so every node and every child process of
this run shares the domain and no other run (parallel CI jobs, a developer's graph) can
cross-talk with it: the domain is one that no other run on this host holds (an exclusive
lock on a file per domain, released with the process), since the nodes now refuse a
second publisher on their command topics (docs/faults-and-security.md) and a run sharing
the domain would be one. Helpers the tests share live in support/.
"""

from __future__ import annotations

import contextlib
import fcntl
import gc
import os
import random
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from support.fuzz import FUZZ_CASES
from support.paths import executable

if TYPE_CHECKING:
    from rclpy.context import Context

_DOMAIN_LOCKS = []  # held open for the life of the run


def _claim_domain() -> int:
    """A random domain in 1..101 that no other run on this host holds (any if all are)."""
    domains = random.SystemRandom().sample(range(1, 102), 101)
    for domain in domains:
        lock = open(Path(tempfile.gettempdir()) / f'msm_ros_domain_{domain}.lock', 'a')  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        _DOMAIN_LOCKS.append(lock)
        return domain
    return domains[0]


os.environ['ROS_DOMAIN_ID'] = str(_claim_domain())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)

@pytest.fixture
def context() -> Iterator[Context]:
    """A fresh rclpy Context per test, as rclpy's own tests do."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        _destroy_nodes_of(ctx)
        rclpy.try_shutdown(context=ctx)


def _destroy_nodes_of(ctx) -> None:
    """Destroy every node a test left alive in ``ctx``.

    A shut-down context does not destroy its nodes: a forgotten node keeps its DDS
    participant (and e.g. a best-effort ``/imu`` publisher) discoverable on this run's domain
    until garbage collection, where later tests would see it.
    """
    from rclpy.node import Node
    gc.collect()
    for obj in gc.get_objects():
        if isinstance(obj, Node) and obj.context is ctx:
            with contextlib.suppress(Exception):  # already destroyed (rclpy's errors vary)
                obj.destroy_node()


@pytest.fixture
def processes() -> Iterator[Callable[..., subprocess.Popen]]:
    """Start executables as child processes; any still running at teardown is killed."""
    started: list[subprocess.Popen] = []

    def start(name: str, *args: str) -> subprocess.Popen:
        proc = subprocess.Popen([executable(name), *args], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)


# -- property-based tests (hypothesis): one reproducible profile, the number of cases run ---
def _register_hypothesis_profiles() -> None:
    """``ci`` (the default): derandomized, so a CI run is reproducible, no deadline (the
    machine is shared), example counts sized so test_fuzz_*.py take well under a minute;
    ``thorough`` (HYPOTHESIS_PROFILE=thorough): 10× the examples, random seeds."""
    try:
        from hypothesis import HealthCheck, settings
    except ImportError:  # hypothesis is in the test extra; the other tests do not need it
        return
    relaxed = [HealthCheck.too_slow, HealthCheck.data_too_large]
    settings.register_profile('ci', deadline=None, derandomize=True, max_examples=300,
                              suppress_health_check=relaxed, print_blob=True)
    settings.register_profile('thorough', deadline=None, max_examples=1000,
                              suppress_health_check=relaxed, print_blob=True)
    settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'ci'))


_register_hypothesis_profiles()


def pytest_terminal_summary(terminalreporter) -> None:
    """The number of generated cases each fuzz test ran, and their total."""
    if not FUZZ_CASES:
        return
    terminalreporter.section('fuzz cases run (hypothesis)')
    for name, cases in sorted(FUZZ_CASES.items()):
        terminalreporter.write_line(f'{cases:7d}  {name}')
    terminalreporter.write_line(f'{sum(FUZZ_CASES.values()):7d}  in all')
