# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""SIGKILL and restart of each node mid-run, through real DDS with real processes, and the
pure logic behind what the others do about it.

* controller killed in a lockstep run: the simulator counts the missed replies and steps
  them with zero torque, the restarted controller resumes the loop, the paper's case still
  aligns, and the bag and ``msm_analyze`` show the gap (:func:`~msm_ros.analysis.metrics.
  command_gaps`);
* simulator killed and restarted: the controller's watchdog ends the old stream, and the
  new one gets the torques of a fresh controller, bias re-estimated, bit for bit;
* logger killed and restarted on a new file: both files read, together they cover the run
  but for the restart;
* realtime, controller killed: the simulator's held torque drops to zero after
  ``wrench_timeout`` (the body moves freely: |L|² stays put), and the restarted controller
  takes over again.

Every wait is on an observable event (a log line, a sample, a file); the few sleeps only
give DDS time to match a subscription that an event showed exists, as in test_two_hosts.
"""

from __future__ import annotations

import itertools
import json
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from msm_ros.analysis.metrics import command_gaps
from msm_ros.apps.analyze import main as analyze_main
from msm_ros.bag.reader import read_bag
from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import controller_specs
from msm_ros.servo.core import WatchdogState
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from support.paths import executable
from support.processes import (
    PERIOD_NS,
    Observer,
    gone,
    logger_args,
    params_file,
    recorded,
    relative_steps,
    start_recorded_loop,
    until,
    write_gap_bag,
)


def test_command_gaps_are_stepped_samples_without_their_wrench():
    stamps = np.arange(20) * PERIOD_NS
    answered = np.delete(stamps, [3, 4, 5, 11, 19])  # 19: the last sample, never stepped
    gaps = command_gaps(np.concatenate(([0, 0], stamps)), answered)  # 0 re-sent twice
    assert (gaps.count, gaps.samples) == (2, 4)
    assert gaps.intervals == [[0.3, 0.6], [1.1, 1.2]]
    assert gaps.total_s == pytest.approx(0.4, rel=1e-15)
    assert gaps.longest_s == pytest.approx(0.3, rel=1e-15)
    realtime = command_gaps(stamps, answered, min_samples=3)  # a lone sample is held over
    assert (realtime.count, realtime.samples, realtime.intervals) == (1, 3, [[0.3, 0.6]])
    assert command_gaps(stamps, stamps).as_dict() == {
        'count': 0, 'samples': 0, 'total_s': 0.0, 'longest_s': 0.0, 'intervals': [],
        'min_samples': 1, 'holes': 0}
    with pytest.raises(ValueError, match='min_samples must be >= 1, got 0'):
        command_gaps(stamps, stamps, min_samples=0)


def test_a_command_gap_ends_where_the_recording_lost_samples():
    """Samples 30–39 lost by the logger (IMU and wrench): 28 and 29 without a wrench make a gap
    of 0.2 s (the step across the hole counts one period), 40 without one starts another."""
    stamps = np.delete(np.arange(50) * PERIOD_NS, range(30, 40))
    answered = stamps[~np.isin(stamps, np.array([28, 29, 40]) * PERIOD_NS)]
    gaps = command_gaps(stamps, answered)
    assert (gaps.count, gaps.samples, gaps.holes) == (2, 3, 1)
    assert gaps.intervals == [[2.8, 3.0], [4.0, 4.1]]
    assert gaps.longest_s == pytest.approx(0.2, rel=1e-15)
    assert command_gaps(stamps, answered, min_samples=3).count == 0  # split: no run of 3
    assert command_gaps(stamps, stamps).holes == 1


def test_msm_analyze_reports_the_command_gaps_of_a_recording(tmp_path, capsys):
    stamps = [k * PERIOD_NS for k in range(40)]
    missing = set(range(10, 17)) | {25}
    bag = write_gap_bag(tmp_path / 'gaps.mcap', stamps,
                        [ns for k, ns in enumerate(stamps) if k not in missing])
    args = [str(bag), '--inertia', '10', '5', '1', '--gain', '0.1', '--no-plots', '--no-csv']
    assert analyze_main([*args, '--output', str(tmp_path / 'lockstep')]) == 0
    report = capsys.readouterr().out
    gaps = json.loads((tmp_path / 'lockstep' / 'summary.json').read_text())['command_gaps']
    assert (gaps['count'], gaps['samples'], gaps['min_samples']) == (2, 8, 1)
    assert gaps['intervals'] == [[1.0, 1.7], [2.5, 2.6]]
    assert gaps['longest_s'] == pytest.approx(0.7, rel=1e-15)
    assert ('command gaps: 2 (8 samples stepped without a wrench), total 0.8 s, longest '
            '0.7 s; 1–1.7 s; 2.5–2.6 s') in report
    assert analyze_main([*args, '--mode', 'realtime', '--output', str(tmp_path / 'rt')]) == 0
    gaps = json.loads((tmp_path / 'rt' / 'summary.json').read_text())['command_gaps']
    assert (gaps['count'], gaps['samples'], gaps['min_samples']) == (1, 7, 3)
    lost = write_gap_bag(tmp_path / 'lost.mcap', stamps[:20] + stamps[30:],
                         stamps[:19] + stamps[30:])
    assert analyze_main([str(lost), *args[1:], '--output', str(tmp_path / 'lost')]) == 0
    assert ('command gaps: 1 (1 samples stepped without a wrench), total 0.1 s, longest 0.1 s; '
            '1.9–2 s; the recording lost IMU samples in 1 place(s), a gap ends at each'
            ) in capsys.readouterr().out


def simulated(**overrides) -> SimulatorCore:
    return SimulatorCore(parse_parameters(simulator_specs(), {'mode': 'realtime', **overrides}),
                         lockstep=False)


def test_realtime_torque_drops_to_zero_once_per_silence():
    body = simulated(wrench_timeout=0.5)
    assert body.poll(100.0) is None  # no command yet: nothing held, no timeout
    assert body.hold_command((0.01, -0.02, 0.03), now=10.0) is None
    assert body.poll(10.5) is None and body.held_torque() == (0.01, -0.02, 0.03)
    body.step(body.held_torque())
    log = body.poll(10.51)
    assert log == 'no command for 0.5 s at t = 0.100 s: holding zero torque (1 command timeouts)'
    assert body.held_torque() == (0.0, 0.0, 0.0) and body.command_timeouts == 1
    assert body.poll(20.0) is None and body.command_timeouts == 1  # once per silence
    assert body.hold_command((0.0, 0.0, 0.1), now=21.0) == 'command resumed at t = 0.100 s'
    assert body.held_torque() == (0.0, 0.0, 0.1)
    assert body.poll(21.4) is None  # the next command is held again
    assert body.poll(21.6) is not None and body.command_timeouts == 2
    summary = body.summary()
    assert body.report(summary, _Lockstep())['command_timeouts'] == 2


class _Lockstep:
    """The counters of a lockstep that never ran (realtime)."""

    missed = stale = 0


def test_wrench_timeout_zero_holds_the_latest_command_forever():
    body = simulated(wrench_timeout=0.0)
    body.hold_command((0.01, 0.0, 0.0), now=0.0)
    assert body.poll(1e9) is None and body.held_torque() == (0.01, 0.0, 0.0)
    assert body.command_timeouts == 0


def test_magnetorquer_dipole_is_released_after_wrench_timeout():
    body = simulated(wrench_timeout=0.2, actuation='magnetorquer')
    body.measure_field()
    torque, reason = body.take_dipole('body', [5.0, -3.0, 2.0])
    assert reason == '' and body.hold_command(torque, now=0.0) is None
    assert np.linalg.norm(body.held_torque()) > 0.0
    assert body.poll(0.3) is not None
    assert body.dipole == (0.0, 0.0, 0.0) and body.held_torque() == (0.0, 0.0, 0.0)


CONTROLLER = {'estimate_bias_at_rest': True, 'rest_bias_samples': 5, 'lowpass_cutoff_hz': 1.0,
              'slew_rate_limit': 0.05, 'imu_timeout': 0.5}


def fresh_torques(stream: list[tuple[int, tuple[float, float, float]]],
                  servo: ControllerCore | None = None, start: float = 0.0) -> list:
    """The torques a pipeline (default: a fresh one with :data:`CONTROLLER`) publishes for
    ``stream`` (stamp ns, ω rad/s), in order; exact re-sends are answered again."""
    servo = servo or ControllerCore.from_parameters(
        parse_parameters(controller_specs(), CONTROLLER))
    out = []
    for k, (stamp, omega) in enumerate(stream):
        reply = servo.on_sample(stamp, 'body', omega, now=start + 1e-3 * k)
        assert reply.action in (Action.PUBLISH, Action.RESEND), reply
        out.append(reply.torque)
    return out


def test_new_stream_after_silence_gets_fresh_controller_torques():
    rng = np.random.default_rng(5)
    old = [(k * PERIOD_NS, tuple(rng.normal(scale=0.3, size=3).tolist())) for k in range(30)]
    new = [(k * PERIOD_NS, tuple(rng.normal(scale=0.3, size=3).tolist())) for k in range(30)]
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), CONTROLLER))
    fresh_torques(old, servo)
    old_bias = servo.bias.copy()
    assert servo.bias_estimator is None and np.any(old_bias)
    assert servo.poll(10.0).action is Action.ZERO
    assert servo.watchdog.state is WatchdogState.TIMED_OUT
    # a restarted simulator: stamps go back to 0, re-sent once (its handshake)
    first = servo.on_sample(0, 'body', new[0][1], now=11.0)
    assert first.log.startswith('new imu stream from stamp 0 ns after ') and \
        'estimating the gyro bias at rest again' in first.log
    torques = [first.torque, *fresh_torques([new[0], *new[1:]], servo, start=11.1)]
    expected = fresh_torques([new[0], new[0], *new[1:]])
    assert torques == expected  # bit for bit, including the re-sent first sample
    assert torques[:5] == [(0.0, 0.0, 0.0)] * 5  # the bias is estimated again: zero torque
    assert not np.array_equal(servo.bias, old_bias) and servo.bias_estimator is None
    assert dict(servo.diagnostics(12.0)[2])['imu streams'] == '2'


def test_re_sends_of_the_first_sample_keep_the_stream_alive():
    """A lockstep simulator re-sends its first sample until its reply arrives (discovery):
    the IMU is not silent, so no new stream (and no new bias estimate) starts meanwhile."""
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), CONTROLLER))
    omega = (0.1, 0.02, 0.1)
    assert servo.on_sample(0, 'body', omega, now=0.0).action is Action.PUBLISH
    for k in range(1, 10):  # every 0.1 s for 0.9 s, longer than imu_timeout 0.5 s
        assert servo.on_sample(0, 'body', omega, now=0.1 * k).action is Action.RESEND
        assert servo.poll(0.1 * k + 0.05) is None
    assert servo.watchdog.state is WatchdogState.ACTIVE and servo.streams == 1


# -- through DDS -----------------------------------------------------------------------------
GAP_CASE = {'gain': 0.1, 'momentum': (0.1, 0.1, 1.0), 'duration': 300.0}  # aligns with L(1)


@pytest.mark.dds
def test_controller_killed_in_lockstep_is_a_counted_free_gap(tmp_path, start, observer):
    duration = GAP_CASE['duration']
    params = params_file(tmp_path / 'params.yaml', simulator=f"""
        mode: lockstep
        initial_angular_momentum: {list(GAP_CASE['momentum'])}
        duration: {duration}
        lockstep_timeout: 0.5""", controller=f"""
        gain: {GAP_CASE['gain']}
        imu_timeout: 5.0""")  # its zero (stamped as the last sample) comes after any timeout
    bag = tmp_path / 'run.mcap'
    logger, controller, simulator = start_recorded_loop(
        start, params, bag, short_lease='controller', flush_period=0.2,
        topics='imu, wrench, /diagnostics')
    observer.wait_for_stamp(20 * 10 * PERIOD_NS, watched=simulator)  # 20 s: far from aligned
    killed_ns, before = time.time_ns(), simulator.text().count('no publisher on /wrench')
    controller.kill()
    text = simulator.wait_for('stepping with zero torque (1 missed)', spin=observer.spin)
    first_missed = float(re.search(r'no wrench for t = ([0-9.]+) s', text).group(1))
    # two more missed replies, then the restart, with the simulator held meanwhile so the
    # logger (running) matches the new controller before it can answer anything
    observer.wait_for_stamp(round(first_missed * 1e9) + 2 * PERIOD_NS, watched=simulator)
    gone(simulator, '/wrench', before, observer.spin)
    simulator.signal(signal.SIGSTOP)
    try:
        # wrench_subscribers 3 (simulator, logger, observer): the restarted controller answers
        # nothing the recorder could miss, however late the logger matches it
        restarted = start('controller2', 'msm_controller', '--ros-args', '--params-file',
                          params, '-p', 'wrench_subscribers:=3')
        # the new controller is discovered: its /diagnostics are in the recording and its
        # wrench publisher matched here; the logger's wrench subscription matches with it
        until(lambda: _recorded_after(bag, '/diagnostics', killed_ns), 120.0, observer.spin,
              'diagnostics of the restarted controller in the recording', restarted)
        until(lambda: observer.wrench_subscription.get_publisher_count() > 0, 60.0,
              observer.spin, 'the restarted controller\'s wrench publisher', restarted)
        time.sleep(0.5)
    finally:
        simulator.signal(signal.SIGCONT)
    until(lambda: simulator.proc.poll() is not None, 300.0, observer.spin, 'end of the run')
    assert simulator.proc.returncode == 0, simulator.text()
    report = simulator.summary()
    assert restarted.stop() == 0 and logger.stop() == 0

    assert report['steps'] == round(duration / 0.1) and report['missed_replies'] >= 3
    final = np.array(report['angular_momentum'])
    alignment = np.degrees(np.arccos(min(1.0, abs(final[0]) / np.linalg.norm(final))))
    assert alignment < 0.1  # the paper's case still aligns with L(1)

    recording = read_bag(bag)
    assert recording.damage == []
    imu, wrench = recording.imu(), recording.wrench()
    gaps = command_gaps(imu.stamp_ns, wrench.stamp_ns)
    context = f'{gaps.as_dict()}\nsimulator: {report}\nlogger: {logger.text()}'
    first_ns = round(first_missed * 1e9) + int(imu.stamp_ns.min())
    # the killed controller's last answer can reach the logger and not the simulator (killed
    # between the two sends, or before repairing a lost packet; seen in CI): then the bag's gap
    # starts one sample after the first missed reply
    heard = int(np.isin(first_ns, wrench.stamp_ns))
    # every other missed reply is a sample stepped without a wrench in the bag, but one
    # answered after the timeout (stale) or dropped while the simulator's graph did not name
    # the restarted controller yet (blocked): the logger heard those (both seen in CI). The
    # bag's gap may be longer (the logger can match the restarted controller's wrench late,
    # seen in CI), and it holds the three replies waited for above but the one heard.
    unheard = (report['missed_replies'] - report['stale_replies'] - report['blocked_commands']
               - heard)
    assert gaps.samples >= max(unheard, 3 - heard) and gaps.count >= 1, context
    start = (first_ns + heard * PERIOD_NS - int(imu.stamp_ns.min())) / 1e9  # as command_gaps
    kill_gap = next((iv for iv in gaps.intervals if iv[0] <= start < iv[1]), None)
    assert kill_gap is not None and kill_gap[1] - kill_gap[0] >= (3 - heard) * 0.1 - 1e-9, \
        context
    # any other gap is wrenches the logger counted lost: a logger starved for a moment drops
    # what lockstep's pace sent meanwhile (seen in CI, and by SIGSTOP of the logger)
    others = sum(round((end - begin) / 0.1) for begin, end in gaps.intervals
                 if [begin, end] != kill_gap)
    assert others <= logger.dropped('/wrench'), context
    # ... and exactly the missed replies were stepped with zero torque, one run of them from
    # the first: the free body keeps |L|² (round-off), the servo changes it by far more. The
    # watchdog's zero of a controller whose answer was dropped would be one more: imu_timeout
    # 5 s makes it stale
    changes = relative_steps(imu.stamp_ns, imu.angular_velocity)
    run = list(itertools.takewhile(lambda ns: changes.get(ns, 1.0) < 1e-13,
                                   itertools.count(first_ns, PERIOD_NS)))
    assert len(run) == report['missed_replies']
    around = [changes[ns] for ns in (first_ns - PERIOD_NS, run[-1] + PERIOD_NS) if ns in changes]
    assert around and min(around) > 1e-9

    out = tmp_path / 'analysis'
    assert subprocess.run([executable('msm_analyze'), str(bag), '--inertia', '10', '5', '1',
                           '--gain', '0.1', '--no-plots', '--no-csv', '--output', str(out)],
                          capture_output=True, text=True, check=True).stdout.count(
        f"command gaps: {gaps.count} ({gaps.samples} samples stepped") == 1
    assert json.loads((out / 'summary.json').read_text())['command_gaps'] == gaps.as_dict()
    print(f"\ncontroller killed at t ≈ {first_missed:.1f} s: {report['missed_replies']} missed "
          f'replies, {gaps.count} gap(s), total {gaps.total_s:.1f} s, longest '
          f'{gaps.longest_s:.1f} s of sim time; final alignment {alignment:.2e} deg')



def _recorded_after(bag: Path, topic: str, after_ns: int) -> bool:
    """Whether the file holds a message of ``topic`` received after ``after_ns`` (wall)."""
    data = recorded(bag, topic)
    return data is not None and bool(np.any(data.log_time_ns > after_ns))


def _split_runs(stamps: np.ndarray) -> int:
    """The index (in log order) where the stamps go back: the restarted simulator's first."""
    back = np.flatnonzero(np.diff(stamps) < 0)
    assert back.size == 1, f'expected one restart, stamps go back at {back.tolist()}'
    return int(back[0]) + 1


def _recorded_restart(bag: Path) -> bool:
    """Whether the file being written already holds imu stamps that go back (flushed)."""
    imu = recorded(bag, '/imu')
    if imu is None or imu.series is None:
        return False
    stamps = imu.series.stamp_ns[np.argsort(imu.log_time_ns, kind='stable')]
    return bool(np.any(np.diff(stamps) < 0))


@pytest.mark.dds
def test_restarted_simulator_gets_fresh_controller_torques(tmp_path, start, observer):
    controller = '\n'.join(['gain: 0.1', *(f'{k}: {json.dumps(v)}' for k, v in
                                           CONTROLLER.items())])
    params = params_file(tmp_path / 'first.yaml', controller=controller, simulator="""
        mode: lockstep
        duration: 300.0
        lockstep_timeout: 30.0""")
    second = params_file(tmp_path / 'second.yaml', controller=controller, simulator="""
        mode: lockstep
        initial_angular_momentum: [0.1, 1.0, 0.1]
        duration: 30.0
        lockstep_timeout: 30.0""")
    bag = tmp_path / 'run.mcap'
    logger, ctl, simulator = start_recorded_loop(start, params, bag, short_lease='simulator',
                                                 flush_period=0.2)
    ctl.wait_for('gyro bias estimated at rest', spin=observer.spin)
    observer.wait_for_stamp(5 * 10 * PERIOD_NS, watched=simulator)
    before = ctl.text().count('no publisher on /imu')
    simulator.kill()
    ctl.wait_for('no imu for 0.5 s', spin=observer.spin)  # the watchdog ends the stream
    gone(ctl, '/imu', before, observer.spin)
    ctl.signal(signal.SIGSTOP)  # held until the logger has recorded the new simulator's
    try:  # first sample (re-sent until the controller answers)
        again = start('simulator2', 'msm_simulator', '--ros-args', '--params-file', second)
        until(lambda: _recorded_restart(bag), 60.0, observer.spin,
              'the restarted simulator in the recording', again)
    finally:
        ctl.signal(signal.SIGCONT)
    until(lambda: again.proc.poll() is not None, 120.0, observer.spin, 'end of the new run')
    assert again.proc.returncode == 0, again.text()
    assert again.summary()['steps'] == 300
    text = ctl.wait_for('gyro bias estimated at rest', count=2, spin=observer.spin)
    assert text.count('new imu stream from stamp ') == 1
    assert 'estimating the gyro bias at rest again' in text
    # The stream starts at stamp 0, or later: samples of a publisher the controller's graph
    # does not name yet are answered zero, not used (command authority); the resumed
    # controller's discovery takes up to seconds on a loaded machine (63 periods seen), and
    # at least the last 100 samples are compared
    begin = int(re.search(r'new imu stream from stamp (\d+) ns', text).group(1))
    assert begin <= 200 * PERIOD_NS
    assert ctl.stop() == 0 and logger.stop() == 0

    recording = read_bag(bag)
    imu_log = recording.topics['/imu'].log_time_ns
    imu, wrench = recording.imu(), recording.wrench()
    order = np.argsort(imu_log, kind='stable')
    stamps, omega = imu.stamp_ns[order], imu.angular_velocity[order]
    restart = _split_runs(stamps)
    new_stamps, first = np.unique(stamps[restart:], return_index=True)
    assert new_stamps[0] == 0 and new_stamps[-1] == 30 * 10 * PERIOD_NS
    new_stamps, first = new_stamps[new_stamps >= begin], first[new_stamps >= begin]
    stream = [(int(ns), tuple(omega[restart + k].tolist()))
              for ns, k in zip(new_stamps, first, strict=True)]
    expected = np.array(fresh_torques(stream))
    after = recording.topics['/wrench'].log_time_ns >= imu_log[order][restart]
    answered, at = np.unique(wrench.stamp_ns[after], return_index=True)
    common, i_new, i_answer = np.intersect1d(new_stamps, answered, return_indices=True)
    assert common.size == new_stamps.size  # every sample of the new run was answered
    np.testing.assert_array_equal(wrench.torque[after][at[i_answer]], expected[i_new])
    assert np.all(expected[:5] == 0.0) and np.all(np.abs(expected[5:]).max(axis=1) > 0.0)
    print(f'\nnew stream after the simulator restart from {begin} ns: {new_stamps.size} samples, '
          'torques equal '
          'to a fresh controller\'s bit for bit, bias estimated again on the first 5')


class _NONE:
    """No topic recorded yet: no message."""

    count = 0


def _contiguous(stamps: np.ndarray) -> tuple[int, int]:
    """First and last of the stamps (ns) of the run, asserted to be every control period
    between; not the controller's watchdog zero torques, stamped with the wall clock."""
    unique = np.unique(stamps[stamps < 10**15])  # sim time: less than 11 days
    assert unique.size and np.all(np.diff(unique) == PERIOD_NS), 'holes in the stamps'
    return int(unique[0]), int(unique[-1])


def _last_imu_stamp(bag: Path) -> int:
    """The newest imu stamp (ns) flushed into the file being written, or -1."""
    data = recorded(bag, '/imu')
    return -1 if data is None or not data.count else int(
        read_bag(bag, topics=['/imu']).imu().stamp_ns.max())


@pytest.mark.dds
def test_restarted_logger_leaves_two_files_covering_the_run(tmp_path, start, observer):
    # realtime at 10 Hz: the run waits for nobody, and no recorder falls 10 samples behind
    # (the depth of the simulator's reliable history) on a loaded machine
    flush = 0.5
    params = params_file(tmp_path / 'params.yaml', simulator="""
        mode: realtime
        real_time_factor: 1.0
        duration: 0.0""")
    first, second = tmp_path / 'first.mcap', tmp_path / 'second.mcap'
    logger = start('logger', 'msm_logger', *logger_args(first, flush))
    logger.wait_for('recording to ')
    simulator = start('simulator', 'msm_simulator', '--ros-args', '--params-file', params)
    logger.wait_for('recording /imu', spin=observer.spin)
    controller = start('controller', 'msm_controller', '--ros-args', '--params-file', params)
    logger.wait_for('recording /wrench', spin=observer.spin)
    until(lambda: (recorded(first, '/wrench') or _NONE).count > 0, 60.0, observer.spin,
          'a flush of the first file with wrenches', logger)  # both topics are on disk
    observer.wait_for_stamp(observer.latest() + 3 * PERIOD_NS, watched=simulator)  # any time
    # the observer may match the simulator later than the logger did: the first file must
    # reach into what it saw, or the gap's samples before its first are in neither
    seen_from = observer.samples[0][0]
    until(lambda: _last_imu_stamp(first) >= seen_from, 60.0, observer.spin,
          'a flush of the first file up to the observer\'s first sample', logger)
    killed_ns = time.time_ns()
    logger.kill()
    restarted = start('logger2', 'msm_logger', *logger_args(second, flush))
    restarted.wait_for('recording /imu', spin=observer.spin)
    restarted.wait_for('recording /wrench', spin=observer.spin)
    until(lambda: all((recorded(second, topic) or _NONE).count > 0
                      for topic in ('/imu', '/wrench')), 60.0, observer.spin,
          'a flush of the second file with both topics', restarted)
    observer.wait_for_stamp(observer.latest() + 20 * PERIOD_NS, watched=simulator)
    end_ns = observer.latest()
    assert simulator.stop() == 0
    assert controller.stop() == 0 and restarted.stop() == 0

    killed, kept = read_bag(first), read_bag(second)
    assert kept.damage == []
    first_imu, first_wrench = killed.imu(), killed.wrench()
    start1, last1 = _contiguous(first_imu.stamp_ns)
    wrench1 = _contiguous(first_wrench.stamp_ns)
    assert wrench1[0] > start1 and last1 - wrench1[1] <= PERIOD_NS  # the controller came later
    first2, last2 = _contiguous(kept.imu().stamp_ns)
    wrench2 = _contiguous(kept.wrench().stamp_ns)
    assert last2 >= end_ns and last2 - wrench2[1] <= PERIOD_NS  # to the end of the run
    # the two files meet only across the restart gap, which the run went through
    assert last1 < first2 and wrench1[1] < wrench2[0]
    assert {ns for ns, _ in observer.samples} >= set(range(last1, first2 + 1, PERIOD_NS))
    lost_s = (killed_ns - int(killed.topics['/imu'].log_time_ns.max())) / 1e9
    print(f'\nlogger killed: the first file ({first.stat().st_size} bytes, damage '
          f'{killed.damage}) ends at t = {last1 / 1e9:.1f} s, {lost_s:.3f} s of wall time '
          f'before the kill (flush_period {flush} s); the second covers '
          f'{first2 / 1e9:.1f}–{last2 / 1e9:.1f} s: {(first2 - last1) // PERIOD_NS - 1} '
          'samples (restart gap) in neither')


@pytest.mark.dds
def test_killed_realtime_controller_frees_the_body_then_resumes(tmp_path, start, observer):
    params = params_file(tmp_path / 'params.yaml', simulator="""
        mode: realtime
        real_time_factor: 1.0
        duration: 0.0
        wrench_timeout: 0.5""")
    controller = start('controller', 'msm_controller', '--ros-args', '--params-file', params,
                       short_lease=True)
    simulator = start('simulator', 'msm_simulator', '--ros-args', '--params-file', params)
    observer.wait_for_stamp(10 * PERIOD_NS, watched=simulator)
    until(lambda: any(v > 1e-9 for v in relative_steps(*_samples(observer)).values()), 60.0,
          observer.spin, 'a step under the servo torque', controller)
    before = simulator.text().count('no publisher on /wrench')
    controller.kill()
    text = simulator.wait_for('wrench: no command for 0.5 s at t = ', spin=observer.spin)
    timeout = re.search(r'at t = ([0-9.]+) s: holding zero torque \(1 command timeouts\)', text)
    zeroed_ns = round(float(timeout.group(1)) * 1e9)
    observer.wait_for_stamp(zeroed_ns + 5 * PERIOD_NS, watched=simulator)
    gone(simulator, '/wrench', before, observer.spin)
    restarted = start('controller2', 'msm_controller', '--ros-args', '--params-file', params)
    text = simulator.wait_for('wrench: command resumed at t = ', spin=observer.spin)
    resumed_ns = round(float(re.search(r'resumed at t = ([0-9.]+) s', text).group(1)) * 1e9)
    observer.wait_for_stamp(resumed_ns + 5 * PERIOD_NS, watched=simulator)
    assert restarted.stop() == 0 and simulator.stop() == 0
    assert text.count('no command for') == 1 and text.count('command resumed') == 1

    changes = relative_steps(*_samples(observer))
    free = [v for ns, v in changes.items() if zeroed_ns <= ns < resumed_ns]
    held = [v for ns, v in changes.items() if ns == zeroed_ns - PERIOD_NS]
    servo = [v for ns, v in changes.items() if resumed_ns <= ns < resumed_ns + 5 * PERIOD_NS]
    assert len(free) >= 5 and max(free) < 1e-13  # zero torque: |L|² kept to round-off
    assert held and held[0] > 1e-9  # the step before: the dead controller's torque, held
    assert servo and min(servo) > 1e-9  # the restarted controller's torque acts again
    print(f'\nrealtime: torque zero from t = {zeroed_ns / 1e9:.1f} s (wrench_timeout 0.5 s '
          f'after the kill) to {resumed_ns / 1e9:.1f} s: {len(free)} free steps, max '
          f'|Δ|L|²|/|L|² {max(free):.1e} (under torque {min(servo):.1e})')


def _samples(observer: Observer) -> tuple[np.ndarray, np.ndarray]:
    stamps = np.array([ns for ns, _ in observer.samples], dtype=np.int64)
    omega = np.array([w for _, w in observer.samples]).reshape(-1, 3)
    return stamps, omega
