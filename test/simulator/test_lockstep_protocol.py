# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The simulator's lockstep protocol as a pure state machine (msm_ros.simulator.lockstep)."""

from __future__ import annotations

import pytest

from msm_ros.servo.core import LOG_PERIOD
from msm_ros.simulator.lockstep import HANDSHAKE_PERIOD, Lockstep, Poll

STEP = 100_000_000


def test_poll_period_is_handshake_period_or_quarter_timeout():
    assert Lockstep(1.0, now=0.0).poll_period == HANDSHAKE_PERIOD
    assert Lockstep(0.2, now=0.0).poll_period == pytest.approx(0.05)


def test_first_sample_is_resent_until_answered_never_timing_out():
    protocol = Lockstep(0.3, now=0.0)
    protocol.sent(0, 0.0)
    polls = [protocol.poll(t) for t in (0.1, 0.2, 1.0, 4.0)]
    assert polls == [Poll.RESEND] * 4 and protocol.missed == 0
    assert protocol.poll(LOG_PERIOD + 0.1) is Poll.RESEND_AND_LOG
    assert protocol.poll(LOG_PERIOD + 0.2) is Poll.RESEND  # one line per period
    assert protocol.poll(2 * LOG_PERIOD + 0.2) is Poll.RESEND_AND_LOG
    assert protocol.reply(0) and protocol.answered
    assert protocol.poll(20.0) is Poll.NOTHING  # nothing is awaited until the next sample


def test_only_the_awaited_stamp_steps_others_count_as_stale():
    protocol = Lockstep(1.0, now=0.0)
    protocol.sent(0, 0.0)
    assert not protocol.reply(STEP) and protocol.stale == 1  # not the awaited stamp
    assert protocol.reply(0)
    assert not protocol.reply(0) and protocol.stale == 2  # a second reply: none awaited
    protocol.sent(STEP, 0.5)
    assert protocol.reply(STEP) and protocol.stale == 2


def test_silent_controller_times_out_once_per_sample():
    protocol = Lockstep(0.3, now=0.0)
    protocol.sent(0, 0.0)
    assert protocol.reply(0)
    protocol.sent(STEP, 1.0)
    assert protocol.poll(1.25) is Poll.NOTHING
    assert protocol.poll(1.35) is Poll.TIMEOUT and protocol.missed == 1
    assert protocol.poll(1.45) is Poll.NOTHING  # the zero-torque step sends the next one
    assert not protocol.reply(STEP) and protocol.stale == 1  # too late: stale
    protocol.sent(2 * STEP, 1.5)
    protocol.resent(1.7)  # a re-send restarts the wait
    assert protocol.poll(1.9) is Poll.NOTHING and protocol.poll(2.05) is Poll.TIMEOUT
    assert protocol.missed == 2


def test_after_stop_nothing_is_awaited_and_every_reply_is_stale():
    protocol = Lockstep(0.3, now=0.0)
    protocol.sent(0, 0.0)
    protocol.stop()
    assert protocol.poll(10.0) is Poll.NOTHING
    assert not protocol.reply(0) and protocol.stale == 1
