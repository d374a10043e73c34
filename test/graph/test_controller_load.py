# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A 10 kHz IMU burst for 10 s against the running controller."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from msm_ros.nodes.conversions import stamp_to_ns
from msm_ros.nodes.runtime import spin_until
from support.peer import MS, Peer, start_controller, torque

pytestmark = pytest.mark.dds

RATE, SECONDS = 10_000, 10.0
US = 1000


def rss_kib(pid: int) -> int:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise AssertionError('no VmRSS')


def test_10khz_burst_leaves_controller_alive_on_latest_sample(context, processes) -> None:
    proc = start_controller(processes, 'imu_timeout:=30.0')
    peer = Peer(context)
    start = 1000 * MS
    peer.connect(start)
    rss_before = rss_kib(proc.pid)
    sent, began = 0, time.monotonic()
    first = start + 10 * MS
    while (elapsed := time.monotonic() - began) < SECONDS:
        for _ in range(int(elapsed * RATE) - sent):  # catch up to the 10 kHz schedule
            peer.send(first + sent * 100 * US, omega=(0.3, -0.2, 0.5 + 1e-6 * (sent % 100)))
            sent += 1
    burst_end = first + (sent - 1) * 100 * US
    rss_after = rss_kib(proc.pid)
    final = burst_end + MS
    answer = peer.connect(final)
    assert proc.poll() is None
    # answered samples, newest first: the one before the final one came from the burst's end,
    # not from a backlog of queued samples
    answered = sorted(stamp_to_ns(w.header.stamp) for w in peer.wrenches)
    latest_from_burst = max(s for s in answered if s <= burst_end)
    backlog = (burst_end - latest_from_burst) // (100 * US)
    rates = [float(kv.value) for array in peer.diagnostics for st in array.status
             for kv in st.values if kv.key == 'input rate [Hz]']
    print(f'\ncontroller input rate (diagnostics during the burst) up to {max(rates):.0f} Hz')
    print(f'burst: {sent} samples in {SECONDS} s ({sent / SECONDS:.0f} Hz); controller RSS '
          f'{rss_before} KiB -> {rss_after} KiB (+{rss_after - rss_before} KiB); newest '
          f'answered burst sample was {backlog} samples before the burst end')
    assert stamp_to_ns(answer.header.stamp) >= final
    assert backlog < 0.05 * sent
    assert rss_after - rss_before < 20 * 1024
    assert np.all(np.isfinite(torque(answer)))
    spin_until(peer.executor, lambda: False, 0.5)
    assert max(stamp_to_ns(w.header.stamp) for w in peer.wrenches) == stamp_to_ns(
        answer.header.stamp)  # nothing older trickles in after the latest answer
