# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Fixtures of the whole-graph tests: node processes and a DDS observer."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from support.processes import Observer, Process


@pytest.fixture
def start(tmp_path) -> Iterator[Callable[..., Process]]:
    """Start executables (``start(tag, name, *args)``); any still running at teardown is
    killed."""
    started: list[Process] = []

    def launch(tag: str, name: str, *args: str, short_lease: bool = False) -> Process:
        started.append(Process(tmp_path, tag, name, *args, short_lease=short_lease))
        return started[-1]

    yield launch
    for process in started:
        if process.proc.poll() is None:
            process.kill()


@pytest.fixture
def observer(context) -> Iterator[Observer]:
    watcher = Observer(context)
    yield watcher
    watcher.close()
