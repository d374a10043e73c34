# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A controller killed and restarted again and again in a recorded lockstep run: every
wrench the simulator stepped with is in the bag (or counted dropped by the logger, which a
machine too loaded for lockstep's pace can starve); the only samples without one are the
replies it missed (each stepped with zero torque: |L|² kept to round-off).

Each restarted controller is a new DDS participant that the logger and the simulator discover
independently, at times seconds apart (seen in CI). Here the logger is held (SIGSTOP) while
the restarted controller starts, so it always discovers it last: a controller that answered
at once sent the simulator replies the recording never heard. With ``wrench_subscribers: 3``
(simulator, logger, this test's observer) it answers nothing until all three are matched.
Every wait is on an observable event (a log line, a sample).
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import pytest

from msm_ros.analysis.metrics import command_gaps
from msm_ros.bag.reader import read_bag
from support.processes import (
    PERIOD_NS,
    gone,
    params_file,
    recorded,
    relative_steps,
    start_recorded_loop,
)

pytestmark = pytest.mark.dds

#: Restarts per run. Each one runs the whole late-discovery sequence (the logger held until
#: the restarted controller waits for it); 4 keep the test under a minute, and one restart
#: already lost replies from the bag without ``wrench_subscribers``.
RESTARTS = 4
SPACING_S = 10.0  # sim s between two kills


def _recorded_wrench(bag: Path, stamp_ns: int) -> bool:
    """Whether the file being written holds a wrench stamped ``stamp_ns`` (flushed)."""
    data = recorded(bag, '/wrench')
    return data is not None and data.series is not None and stamp_ns in data.series.stamp_ns


def _kill_between_replies(controller, simulator, watcher, bag: Path) -> None:
    """SIGKILL with no reply half delivered (one the simulator took and the logger did not
    get yet would be lost with the process, whatever the recorder does): the simulator is
    held until the controller's watchdog has seen the silence, so every sample it got is
    answered, and until the last answer is in the file (a packet the logger dropped is
    repaired only after the writer's next heartbeat; seen in CI), or 5 s (that sample may not
    have reached the controller)."""
    before = controller.text().count('no imu for')
    simulator.signal(signal.SIGSTOP)
    try:
        controller.wait_for('no imu for', count=before + 1, spin=watcher.spin)
        last, end = watcher.latest(), time.monotonic() + 5.0
        while not _recorded_wrench(bag, last) and time.monotonic() < end:
            watcher.spin()
        controller.kill()
    finally:
        simulator.signal(signal.SIGCONT)


def test_every_wrench_taken_across_restarts_is_in_the_bag(
        tmp_path, start, observer):
    params = params_file(tmp_path / 'params.yaml', simulator="""
        mode: lockstep
        initial_angular_momentum: [0.1, 0.1, 1.0]
        duration: 0.0
        lockstep_timeout: 0.5""", controller="""
        gain: 0.1
        wrench_subscribers: 3""")
    bag = tmp_path / 'run.mcap'
    logger, controller, simulator = start_recorded_loop(
        start, params, bag, short_lease='controller', flush_period=0.2)
    for k in range(1, RESTARTS + 1):
        observer.wait_for_stamp(observer.latest() + round(SPACING_S * 1e9), watched=simulator)
        before = simulator.text().count('no publisher on /wrench')
        _kill_between_replies(controller, simulator, observer, bag)
        gone(simulator, '/wrench', before, observer.spin)  # no command authority zeros
        logger.signal(signal.SIGSTOP)  # the logger discovers the new controller last
        try:
            controller = start(f'controller{k}', 'msm_controller', '--ros-args',
                               '--params-file', params, short_lease=True)
            controller.wait_for('imu sample not answered', spin=observer.spin)
        finally:
            logger.signal(signal.SIGCONT)
    observer.wait_for_stamp(observer.latest() + round(SPACING_S * 1e9), watched=simulator)
    assert simulator.stop() == 0 and controller.stop() == 0 and logger.stop() == 0

    recording = read_bag(bag)
    assert recording.damage == []
    imu, wrench = recording.imu(), recording.wrench()
    # ω of each sample: the bag's, and the observer's where the logger (held) dropped one
    omega = {int(ns): w for ns, w in zip(imu.stamp_ns, imu.angular_velocity, strict=True)}
    omega.update((ns, w) for ns, w in observer.samples if ns not in omega)
    samples = np.arange(min(omega), max(omega) + PERIOD_NS, PERIOD_NS)  # the run's grid
    unknown = [int(ns) for ns in samples if int(ns) not in omega]
    # a sample neither recorded nor heard: one a starved logger counted lost (so did the
    # observer), never one it missed unseen
    assert len(unknown) <= logger.dropped('/imu'), (
        f'{len(unknown)} samples neither recorded nor heard:\n{logger.text()}')
    known = np.array(sorted(omega))
    stepped = samples[:-1]  # the last one is published, never stepped
    without = np.setdiff1d(stepped, wrench.stamp_ns)
    changes = relative_steps(known, np.array([omega[int(ns)] for ns in known]))
    # far from aligned (L(0) near L(3)): a servo step changes |L|² by far more than 1e-13;
    # a step not sampled may be one too
    taken = [ns for ns in without.tolist() if changes.get(ns, 1.0) >= 1e-13]
    assert len(taken) <= logger.dropped('/wrench'), (
        f'{len(taken)} wrenches the simulator took are neither in the bag nor counted '
        f'dropped:\n{logger.text()}')
    gaps = command_gaps(samples, wrench.stamp_ns)
    assert gaps.count >= RESTARTS  # the rest: replies missed (zero torque), around each kill
    print(f'\n{RESTARTS} controller restarts: {stepped.size} steps, {without.size} stepped '
          f'without a reply (free) in {gaps.count} gaps, every other wrench in the bag '
          f"(the logger counted {logger.dropped('/wrench')} dropped)")
