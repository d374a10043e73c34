# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The graph under load (real processes, benchmarks/load.py runs them): a ``wrench`` flood at
a lockstep simulator, and msm_logger offered about twice what it sustains.

The flood comes from the authorised source, a controller gone haywire: ``msm_controller``
itself (load.flood_child) flooding its one ``wrench`` publisher between its answers (a second
publisher would block every command instead: test/nodes/test_command_authority.py). The quiet runs
are the real ``msm_controller`` executable.

No timing is asserted: memory as a ratio to the same run without the flood, counts exactly.
The simulator's ``wrench`` subscription is reliable, keep last 10 (nodes/simulator.py
``RELIABLE``): that depth bounds what a flood can queue in it, so the flood costs no memory;
it also means a flood faster than the simulator takes messages evicts the awaited reply from
that history now and then (counted as a missed reply, the step taken with zero torque after
``lockstep_timeout``): the run is bit-identical only while no reply is missed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from msm_ros.bag.recorder import SequenceGaps
from support.paths import REPO

sys.path.insert(0, str(REPO / 'benchmarks'))
import load  # benchmarks/load.py

STEPS = 2000
#: s a lockstep step waits for its reply where no reply may be missed: far beyond a reply's
#: time on a loaded machine, and never waited out when every reply comes.
PATIENT = 30.0
#: The simulator's peak RSS under the flood, at most this times that of the quiet run.
RSS_RATIO = 1.5


@pytest.fixture(scope='module')
def quiet(tmp_path_factory) -> dict:
    """The paper's case, lockstep, STEPS steps, no flood."""
    run = load.lockstep_run(tmp_path_factory.mktemp('quiet'), steps=STEPS,
                           lockstep_timeout=PATIENT)
    assert run['report']['missed_replies'] == 0 and run['report']['steps'] == STEPS
    return run


def _flooded(quiet: dict, folder: Path, rate: float, **options) -> dict:
    run = load.lockstep_run(folder, steps=STEPS, flood_rate=rate, **options)
    report, flood = run['report'], run['flood']
    print(f'flood {rate:g}/s: sent {flood["sent"]} ({flood["sent"] / flood["seconds"]:.0f}/s), '
          f'stale {report["stale_replies"]}, missed {report["missed_replies"]}, peak RSS '
          f'{run["peak_rss_kib"] / 1024:.1f} MiB (quiet {quiet["peak_rss_kib"] / 1024:.1f} MiB, '
          f'ratio {run["peak_rss_kib"] / quiet["peak_rss_kib"]:.3f}), wall {run["wall_s"]:.1f} s '
          f'(quiet {quiet["wall_s"]:.1f} s)')
    assert report['steps'] == STEPS  # the run completes
    assert 0 < report['stale_replies'] <= flood['sent']  # taken and dropped, or lost in the history
    assert report['rejected_frames'] == report['malformed_wrenches'] == 0
    assert run['peak_rss_kib'] <= RSS_RATIO * quiet['peak_rss_kib']  # bounded by the depth
    return run


@pytest.mark.dds
def test_flooding_controller_without_flood_is_msm_controller(quiet, tmp_path) -> None:
    """Rate 0: the flood child answers every sample as the msm_controller executable does (the
    same final state, bit for bit), so what the flooded runs below change is the flood's.
    (Stale replies are not compared: the start-up handshake's re-sent first sample may be
    answered twice, as the quiet run's may, a count of timing.)"""
    run = load.lockstep_run(tmp_path, steps=STEPS, flood_rate=0.0, lockstep_timeout=PATIENT)
    assert run['flood']['sent'] == 0
    assert run['report']['missed_replies'] == 0
    assert load.state(run['report']) == load.state(quiet['report'])


@pytest.mark.dds
def test_wrench_flood_kept_up_with_leaves_the_run_bit_identical(quiet, tmp_path) -> None:
    """1 kHz of wrenches stamped -1 s from the controller itself: every one a stale reply
    (counted, dropped, or overwritten in the history), the run bit-identical to the quiet
    one."""
    run = _flooded(quiet, tmp_path, 1_000.0, lockstep_timeout=PATIENT)
    assert run['report']['missed_replies'] == 0
    assert load.state(run['report']) == load.state(quiet['report'])


@pytest.mark.dds
def test_10khz_wrench_flood_changes_the_run_by_counted_misses(quiet, tmp_path) -> None:
    """10 kHz: about what the simulator takes on a loaded machine. Memory stays bounded and
    the stale replies counted; the final state is the quiet run's unless replies were
    missed (the awaited one evicted from the keep-last-10 history by the flood behind it;
    the controller's publisher, which now carries the flood too, keeps last 10 as well),
    and every one of those is counted. A missed reply costs the step ``lockstep_timeout``:
    0.25 s here (not 1 s) keeps the run short (a reply later than that is counted too)."""
    run = _flooded(quiet, tmp_path, 10_000.0, lockstep_timeout=0.25)
    if run['report']['missed_replies'] == 0:
        assert load.state(run['report']) == load.state(quiet['report'])
    else:
        assert load.state(run['report']) != load.state(quiet['report'])


# -- the logger ---------------------------------------------------------------------------
@pytest.mark.dds
def test_overloaded_logger_reports_drops_and_writes_no_damage(tmp_path) -> None:
    """Two tight-loop publishers (about twice the ~30k msgs/s msm_logger sustains): the
    file reads without damage and recorded + reported dropped = sent to 1 % of the drops.
    Each publisher's messages are numbered by rmw and the logger counts the gaps; with two
    publishers on one topic that count is an estimate (rclpy gives no publisher id with a
    message: SequenceGaps follows each stream by its numbers), measured off by 0–19 in
    10⁵ drops."""
    result = load.overload(2, 3.0, tmp_path)
    print(f'logger overload: {result}')
    assert result['damage'] == []
    assert result['recorded'] > 0 and result['dropped_reported'] > 0  # it was overloaded
    unaccounted = result['sent'] - result['recorded'] - result['dropped_reported']
    assert abs(unaccounted) <= 0.01 * result['dropped_reported']


def test_sequence_gaps_count_what_is_missing_per_publisher() -> None:
    gaps = SequenceGaps()
    for n in (1, 2, 5, 6, 10):  # one publisher: 3, 4, 7, 8, 9 lost
        gaps.add(n)
    assert gaps.dropped == 5
    two = SequenceGaps()
    for n in (100, 1, 101, 2, 104, 3, 4, 6):  # two interleaved publishers: 102, 103 and 5
        two.add(n)
    assert two.dropped == 3
    none = SequenceGaps()
    for n in (None, 0, None):  # an rmw that numbers nothing: nothing counted
        none.add(n)
    assert none.dropped == 0


@pytest.mark.dds
def test_the_logger_reports_its_drops_on_diagnostics(context, tmp_path) -> None:
    from rclpy.parameter import Parameter

    from msm_ros.nodes.logger import LoggerNode
    node = LoggerNode(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'd.mcap'))])
    published = []
    node.diagnostics_pub.publish = published.append
    try:
        node.publish_diagnostics()
        gaps = node.recorder.gaps.setdefault('/imu', SequenceGaps())
        for n in (1, 4):
            gaps.add(n)
        node.publish_diagnostics()
        node.publish_diagnostics()
    finally:
        node.destroy_node()
    levels = [status.level for array in published for status in array.status]
    assert levels == [b'\x00', b'\x01', b'\x00']  # WARN in the period of the drops only
    values = {kv.key: kv.value for kv in published[1].status[0].values}
    assert values['messages dropped'] == '2' and values['dropped /imu'] == '2'
    assert '2 messages dropped' in published[1].status[0].message
    assert 'dropped 2 before recording (/imu 2)' in node.recorder.end_report()
