# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Realtime pacing by deadline (pure, a fake clock): late ticks lose no step, bounded."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.servo.core import Level
from msm_ros.simulator.pacing import Pacer

P = 1e-3  # 1 kHz


def test_a_tick_on_the_grid_takes_exactly_one_step():
    pacer = Pacer(P, now=100.0)
    jitter = np.random.default_rng(1).uniform(0.0, 0.4 * P, 10_000)  # late, never early
    taken = [pacer.due(100.0 + k * P + j) for k, j in enumerate(jitter, start=1)]
    assert taken == [1] * 10_000 and pacer.overruns == 0


def test_missed_ticks_are_caught_up_and_counted_as_overruns():
    pacer = Pacer(P, now=0.0)
    assert pacer.due(0.001) == 1
    assert pacer.due(0.0041) == 3  # ticks 2 and 3 lost: caught up, the due one included
    assert pacer.overruns == 2 and pacer.steps == 4
    assert pacer.due(0.0042) == 0  # nothing due before step 5's deadline (half a period)


def test_over_a_run_with_lost_ticks_the_steps_keep_wall_time():
    pacer = Pacer(P, now=0.0)
    rng = np.random.default_rng(2)
    ticks = np.arange(1, 120_001) * P + rng.uniform(0.0, 0.3 * P, 120_000)
    kept = ticks[rng.random(120_000) > 0.005]  # 0.5 % of the ticks lost, as a busy timer
    steps = sum(pacer.due(t) for t in kept)
    assert abs(steps - 120_000) <= 1  # the factor is 1 within a step over 120 s
    assert pacer.slipped == 0 and pacer.overruns == steps - kept.size  # every lost tick


def test_a_tick_takes_at_most_the_burst_and_the_rest_next():
    pacer = Pacer(P, now=0.0, burst=10)
    assert pacer.due(0.025) == 10  # 25 due
    assert pacer.due(0.0251) == 10 and pacer.due(0.0252) == 5
    assert pacer.steps == 25 and pacer.overruns == 22 and pacer.slipped == 0


def test_a_lag_beyond_max_lag_is_given_up_and_reported():
    pacer = Pacer(P, now=0.0, burst=10, max_lag=0.5)
    assert pacer.due(2.0) == 10  # 2000 due: 10 now, 1990 given up (1.99 s > 0.5 s)
    assert pacer.slipped == 1990
    level, message, values = pacer.diagnostics()
    assert level is Level.WARN and message.startswith('1990 steps given up')
    assert ('slipped steps (given up)', '1990') in values
    assert pacer.due(2.001) == 1  # on the grid again
    assert pacer.diagnostics()[:2] == (Level.OK, 'ok')


def test_a_new_period_starts_a_new_grid_from_now():
    pacer = Pacer(P, now=0.0)
    assert pacer.due(0.010) == 10
    pacer.retime(2 * P, now=0.010)
    assert pacer.due(0.011) == 0 and pacer.due(0.012) == 1 and pacer.due(0.014) == 1


def test_the_first_tick_takes_one_step_however_late():
    pacer = Pacer(P)  # the executor may start spinning long after the node was made
    assert pacer.due(50.0) == 1 and pacer.due(50.001) == 1 and pacer.overruns == 0


@pytest.mark.parametrize('kwargs', [{'period': 0.0}, {'period': float('nan')},
                                    {'period': P, 'burst': 0}, {'period': P, 'max_lag': 0.0}])
def test_bad_pacing_settings_are_refused(kwargs):
    with pytest.raises(ValueError, match='pacing needs'):
        Pacer(now=0.0, **kwargs)
