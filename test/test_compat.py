# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_ros.compat: mcap's private reader hook is used only when it behaves as expected, the
public-API fallback reads the same, and a missing EventsExecutor falls back to
SingleThreadedExecutor."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings

import pytest
from mcap.records import MessageIndex
from mcap.stream_reader import StreamReader

from msm_ros import compat
from msm_ros.bag.cdr import IMU_TYPE, WRENCH_TYPE, decode_imu, decode_wrench_stamped
from msm_ros.bag.reader import read_bag
from support.bags import assert_same, payloads, write_bag


def test_installed_mcap_hook_skips_only_message_indexes():
    assert compat.mcap_hook_works()
    with open_probe() as stream:
        records = list(compat.mcap_stream_reader(stream).records)
    assert records and not any(isinstance(r, MessageIndex) for r in records)


def open_probe():
    from io import BytesIO
    return BytesIO(compat._probe_file())


class _Unchanged(StreamReader):
    """A reader whose hook does nothing special: the Message Index records come through."""


class _DropsEverything(StreamReader):
    def _read_record(self, opcode, length):
        self._stream.read(length)


def test_detection_refuses_a_hook_skipping_anything_else():
    assert not compat.mcap_hook_works(_Unchanged)
    assert not compat.mcap_hook_works(_DropsEverything)


def test_detection_refuses_a_hook_with_another_signature(monkeypatch):
    def _read_record(self, opcode, length, limit=None):  # what a later mcap might have
        return original(self, opcode, length)
    original = StreamReader._read_record
    monkeypatch.setattr(StreamReader, '_read_record', _read_record)
    assert not compat.mcap_hook_works()


def test_detection_refuses_an_mcap_without_the_hook(monkeypatch):
    monkeypatch.delattr(StreamReader, '_read_record')
    assert not compat.mcap_hook_works()


def test_public_reader_fallback_reads_same_arrays_and_damage(tmp_path, monkeypatch):
    imu, wrench = payloads(IMU_TYPE, 800, 21), payloads(WRENCH_TYPE, 600, 22)
    bag = write_bag(tmp_path / 'mixed.mcap', {'/imu': (IMU_TYPE, imu),
                                          '/wrench': (WRENCH_TYPE, wrench)}, 2048)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(bag.read_bytes()[:bag.stat().st_size * 3 // 5])
    fast = read_bag(bag), read_bag(cut)

    readers = []
    monkeypatch.setattr(compat, '_hook_usable', lambda: False)
    original = compat.mcap_stream_reader

    def spy(stream, **options):
        reader = original(stream, **options)
        readers.append(type(reader))
        return reader

    monkeypatch.setattr(compat, 'mcap_stream_reader', spy)
    slow = read_bag(bag), read_bag(cut)
    assert readers == [StreamReader, StreamReader]  # the public reader, not the subclass
    for a, b in zip(fast, slow, strict=True):
        assert_same(a.imu(), b.imu())
        assert_same(a.wrench(), b.wrench())
    assert_same(slow[0].imu(), decode_imu(imu))
    assert_same(slow[0].wrench(), decode_wrench_stamped(wrench))
    # The same break after the same messages (the public reader has also read the Message
    # Index records after the last whole chunk: a later byte).
    assert slow[1].damage and len(slow[1].damage) == len(fast[1].damage) == 1
    assert without_byte(slow[1].damage[0]) == without_byte(fast[1].damage[0])


def without_byte(damage: str) -> str:
    return re.sub(r'after byte \d+', 'after byte N', damage)


def test_core_imports_compat_without_rclpy():
    code = ('import sys, msm_ros.compat, msm_ros.bag\n'
            "assert not [m for m in sys.modules if m.startswith('rclpy')]\n")
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, result.stderr


@pytest.fixture
def default_context():
    """make_executor builds on rclpy's default context."""
    import rclpy
    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


def test_make_executor_uses_the_events_executor_when_present(default_context):
    from rclpy.experimental.events_executor import EventsExecutor

    from msm_ros.nodes.runtime import make_executor
    assert compat.events_executor_factory() is EventsExecutor  # a factory function in Jazzy
    executor = make_executor(events=True)
    try:
        assert type(executor).__name__ == 'EventsExecutor'
        assert type(executor).__module__.startswith('rclpy._rclpy')  # the C++ one
    finally:
        executor.shutdown()


def test_make_executor_falls_back_to_single_threaded(default_context, monkeypatch):
    from rclpy.executors import SingleThreadedExecutor

    from msm_ros.nodes.runtime import make_executor
    monkeypatch.setitem(sys.modules, 'rclpy.experimental.events_executor', None)  # → ImportError
    assert compat.events_executor_factory() is None
    with pytest.warns(RuntimeWarning, match='no rclpy.experimental.events_executor'):
        executor = make_executor(events=True)
    try:
        assert type(executor) is SingleThreadedExecutor
    finally:
        executor.shutdown()
    with warnings.catch_warnings():
        warnings.simplefilter('error')  # no warning when the events executor is not asked for
        plain = make_executor(events=False)
    assert type(plain) is SingleThreadedExecutor
    plain.shutdown()
