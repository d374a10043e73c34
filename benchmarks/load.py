# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark (and the runs of test/graph/test_load.py): the graph under load.

``flood``: the lockstep run of the paper's case (msm_simulator + msm_controller, separate
processes, ``--steps`` steps of 0.1 s), and the same run against a controller gone haywire:
``msm_controller`` itself (:func:`flood_child`) flooding its own ``wrench`` publisher, between
its answers, at ``--flood-rate`` msgs/s with stamps no sample carries (stale replies). The
flood comes from the authorised source: a second publisher on ``wrench`` would instead block
every command (command authority, docs/faults-and-security.md). Figures: the simulator's peak
RSS (the kernel's ru_maxrss of the exited process) in both runs and their ratio, the stale
and missed replies it counted, the flood's achieved rate, and whether the final state (the
summary report without the timing counters) is bit-identical.

``overload``: msm_logger recording ``/imu`` offered ``--publishers`` tight loops of
pre-serialized Imu (each its own process) for ``--seconds`` s, about twice what it sustains
(benchmarks/logger_throughput.py): messages sent, recorded, dropped as the logger reports
them (gaps in the publishers' sequence numbers), the file's damage (none expected).

    python benchmarks/load.py [--steps 3000] [--flood-rate 10000] [--publishers 2]
                              [--seconds 3] [--only flood|overload]

Prints one ``RESULT {json}`` line (rows in run_all.py). Nothing here asserts.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
#: Report entries that count timing, not physics (as test/support/netns.py's TIMING).
TIMING = frozenset({'stale_replies', 'blocked_commands'})
#: The stamp of every flood wrench: -1 s, which no sample of a run carries.
FLOOD_STAMP_NS = -1_000_000_000
#: Paced messages each overload publisher sends after its burst.
TAIL_MARKERS = 20
#: How long an overload publisher waits for the logger to match, and then to acknowledge all.
MATCH_TIMEOUT, ACK_TIMEOUT = 60.0, 60.0
#: The seconds an overload publisher gets to exit once its result is written.
EXIT_GRACE = 10.0
#: The file whose creation starts every overload publisher's burst at once.
GO = 'go'


def _stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


# -- the flood ---------------------------------------------------------------------------
def flood_child(rate: float, out: Path, ros_args: list[str]) -> None:
    """Child process: a controller gone haywire. It is ``msm_controller`` itself
    (:class:`~msm_ros.nodes.controller.ControllerNode`, the same node name, parameters
    ``ros_args``, spun as its executable spins it): every ``imu`` sample answered on its one
    ``wrench`` publisher with the torque of eq. tau.servo.L stamped with the sample's stamp,
    and between the answers, on that same publisher, wrenches stamped :data:`FLOOD_STAMP_NS`
    (which no sample carries: stale replies) at ``rate`` msgs/s (0: none), paced every ms,
    until SIGINT/SIGTERM; then ``{"sent", "seconds"}`` (flood wrenches) is written to ``out``.
    The one publisher is what command authority accepts (msm_ros/servo/authority.py); a
    flood from a second node would block every command instead."""
    from msm_ros.nodes import runtime
    from msm_ros.nodes.controller import ControllerNode

    class FloodingController(ControllerNode):
        def __init__(self) -> None:
            super().__init__()
            self.sent, self.start = 0, time.perf_counter()
            self._flood_data = self._encode(FLOOD_STAMP_NS, 1.0, -1.0, 0.5)
            if rate:
                self.create_timer(0.001, self._flood, clock=self._steady)

        def _flood(self) -> None:
            due = int((time.perf_counter() - self.start) * rate) + 1
            while self.sent < due:
                self.wrench_pub.publish(self._flood_data)
                self.sent += 1

    runtime.init(['load.py', *ros_args])
    node = FloodingController()
    runtime.run(node)
    out.write_text(json.dumps({'sent': node.sent, 'seconds': time.perf_counter() - node.start}))


def _params(path: Path, steps: int, lockstep_timeout: float) -> Path:
    """The paper's case (gain 0.1 s, L(0) = (1, 0.1, 0.1) N·m·s), lockstep, ``steps`` steps
    (a missing reply steps with zero torque after ``lockstep_timeout`` s)."""
    path.write_text(f"""/**:
  ros__parameters:
    inertia: [10.0, 5.0, 1.0]
/simulator:
  ros__parameters:
    initial_angular_momentum: [1.0, 0.1, 0.1]
    mode: lockstep
    dt: 0.1
    control_period: 0.1
    duration: {steps * 0.1}
    lockstep_timeout: {lockstep_timeout}
/msm_controller:
  ros__parameters:
    gain: 0.1
""")
    return path


def wait_rusage(proc: subprocess.Popen, timeout: float) -> tuple[int, int]:
    """Wait for ``proc`` to exit: (its exit code, its peak RSS in KiB, ru_maxrss)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return proc.returncode, usage.ru_maxrss
        time.sleep(0.02)
    proc.kill()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    raise TimeoutError(f'{proc.args[0]} did not finish within {timeout} s')


def lockstep_run(folder: Path, *, steps: int, flood_rate: float | None = None,
                 lockstep_timeout: float = 1.0, timeout: float = 900.0) -> dict:
    """One lockstep run of the paper's case against ``msm_controller`` (``flood_rate``
    None) or against the flooding controller of :func:`flood_child`, which floods its own
    ``wrench`` at ``flood_rate`` msgs/s (0: it is the plain controller): the simulator's
    summary report, peak RSS (KiB), wall s and the flood's figures (None without one)."""
    folder.mkdir(parents=True, exist_ok=True)
    params = str(_params(folder / 'params.yaml', steps, lockstep_timeout))
    ros_args = ['--ros-args', '--params-file', params]
    procs: list[subprocess.Popen] = []

    def start(argv: list[str], log: str) -> subprocess.Popen:
        with open(folder / log, 'w') as out:
            proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT)
        procs.append(proc)
        return proc

    try:
        if flood_rate is None:
            controller = start([str(BIN / 'msm_controller'), *ros_args], 'controller.log')
        else:
            controller = start([sys.executable, __file__, '--flood-child',
                                str(folder / 'flood.json'), '--flood-rate', str(flood_rate),
                                *ros_args], 'controller.log')
        begin = time.monotonic()
        simulator = start([str(BIN / 'msm_simulator'), *ros_args], 'simulator.log')
        code, peak_kib = wait_rusage(simulator, timeout)
        wall = time.monotonic() - begin
        log = (folder / 'simulator.log').read_text()
        if code != 0:
            raise RuntimeError(f'msm_simulator exited with {code}:\n{log[-2000:]}')
        _stop(controller)
        sent = None
        if flood_rate is not None:
            sent = json.loads((folder / 'flood.json').read_text())
    finally:
        _kill(procs)
    return {'report': summary_report(log), 'peak_rss_kib': peak_kib, 'wall_s': wall,
            'flood': sent}


def summary_report(log: str) -> dict:
    """The JSON report of the simulator's ``summary:`` log line."""
    return json.loads(log.split('summary: ', 1)[1].splitlines()[0])


def _kill(procs: list[subprocess.Popen]) -> None:
    """Kill those of ``procs`` still running (after a failure)."""
    for proc in (p for p in procs if p.poll() is None):
        proc.kill()
        proc.wait()


def state(report: dict) -> dict:
    """The report without the :data:`TIMING` counters: what a deterministic run fixes."""
    return {k: v for k, v in report.items() if k not in TIMING}


def flood_figures(steps: int, flood_rate: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        quiet = lockstep_run(Path(tmp) / 'quiet', steps=steps)
        flooded = lockstep_run(Path(tmp) / 'flood', steps=steps, flood_rate=flood_rate)
    sent = flooded['flood']
    return {
        'steps': steps, 'flood_rate_requested': flood_rate,
        'flood_sent': sent['sent'], 'flood_rate': sent['sent'] / sent['seconds'],
        'stale_replies': flooded['report']['stale_replies'],
        'missed_replies': flooded['report']['missed_replies'],
        'identical_state': state(quiet['report']) == state(flooded['report']),
        'peak_rss_mib': flooded['peak_rss_kib'] / 1024,
        'quiet_peak_rss_mib': quiet['peak_rss_kib'] / 1024,
        'rss_ratio': flooded['peak_rss_kib'] / quiet['peak_rss_kib'],
        'wall_s': flooded['wall_s'], 'quiet_wall_s': quiet['wall_s'],
        'wall_ratio': flooded['wall_s'] / quiet['wall_s']}


# -- the logger overload ---------------------------------------------------------------------
def overload_child(index: int, seconds: float, out: Path, topic: str = 'imu') -> None:
    """Child process: once the logger is matched, publish pre-serialized Imu on ``topic``:
    one marker, a tight loop for ``seconds`` s, then :data:`TAIL_MARKERS` paced ones; stamp =
    (``index`` s, n ns) for message n; write ``{"sent", "burst", "seconds"}`` to ``out``.
    Each phase is logged to stderr with its time, so a parent that gives up can say where."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    began = time.monotonic()

    def phase(name: str) -> None:
        print(f'publisher {index} at {time.monotonic() - began:7.2f} s: {name}',
              file=sys.stderr, flush=True)

    rclpy.init()
    node = rclpy.create_node(f'overload_{index}')
    pub = node.create_publisher(Imu, topic, QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    msg = Imu()
    msg.header.frame_id = 'body'
    data = bytearray(serialize_message(msg))
    data[4:8] = index.to_bytes(4, 'little')
    sent = 0

    def send() -> None:
        nonlocal sent
        data[8:12] = sent.to_bytes(4, 'little')
        pub.publish(bytes(data))
        sent += 1

    phase('waiting for the logger')
    matched_by = time.monotonic() + MATCH_TIMEOUT
    while pub.get_subscription_count() == 0:
        if time.monotonic() > matched_by:
            sys.exit(f'publisher {index}: no logger matched in {MATCH_TIMEOUT:.0f} s')
        time.sleep(0.05)
    # all publishers burst together: one that bursts while another is still discovering
    # starves that one's discovery on a loaded machine (and offers half the load)
    out.with_suffix('.ready').touch()
    phase('matched; waiting for the start')
    while not (out.parent / GO).exists():
        if time.monotonic() > matched_by:
            sys.exit(f'publisher {index}: no start in {MATCH_TIMEOUT:.0f} s')
        time.sleep(0.01)
    time.sleep(0.5)
    # Paced markers before and after the burst: the logger sees the first and the last
    # sequence numbers, so a loss at either end of the burst is a gap it can count.
    send()
    time.sleep(0.5)
    phase('burst')
    start = time.perf_counter()
    end = start + seconds
    while time.perf_counter() < end:
        for _ in range(32):
            send()
    elapsed = time.perf_counter() - start
    burst = sent - 1
    phase(f'burst done: {sent} sent')
    time.sleep(1.0)
    for _ in range(TAIL_MARKERS):
        send()
        time.sleep(0.01)
    # reliable: every message in the writer's history, the tail markers last, has reached
    # the logger's reader (a loaded logger can take seconds to catch up with a burst)
    phase('waiting for acknowledgements')
    acked = pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
    out.write_text(json.dumps({'sent': sent, 'burst': burst, 'seconds': elapsed,
                               'acked': acked}))
    phase(f'result written (all acknowledged: {acked})')
    node.destroy_node()
    rclpy.try_shutdown()
    phase('shut down')


def overload(publishers: int, seconds: float, folder: Path) -> dict:
    """msm_logger on /imu against ``publishers`` tight-loop publisher processes: sent,
    recorded, dropped (the logger's end report), the bag's damage and message count."""
    from msm_ros.bag.reader import read_bag

    bag = folder / 'overload.mcap'
    log_path = folder / 'logger.log'
    with open(log_path, 'w') as out:
        logger = subprocess.Popen([str(BIN / 'msm_logger'), '--ros-args', '-p',
                                   f'output:={bag}', '-p', 'topics:=[/imu]'],
                                  stdout=out, stderr=subprocess.STDOUT)
    children = []
    try:
        time.sleep(1.0)
        for index in range(publishers):
            children.append(subprocess.Popen(
                [sys.executable, __file__, '--overload-child', str(index),
                 str(folder / f'publisher{index}.json'), '--seconds', str(seconds)]))
        ready = [folder / f'publisher{index}.ready' for index in range(publishers)]
        ready_by = time.monotonic() + MATCH_TIMEOUT
        while not all(path.exists() for path in ready) and time.monotonic() < ready_by:
            if any(child.poll() is not None for child in children):
                break  # one gave up: _await_result says why
            time.sleep(0.05)
        (folder / GO).touch()
        budget = MATCH_TIMEOUT + ACK_TIMEOUT + seconds + 30.0
        for index, child in enumerate(children):
            _await_result(child, folder / f'publisher{index}.json', logger, log_path, budget)
        time.sleep(0.5)  # the logger's last drain
        _stop(logger)
    finally:
        _kill([logger, *children])
    published = [json.loads((folder / f'publisher{i}.json').read_text())
                 for i in range(publishers)]
    log = log_path.read_text()
    found = re.search(r'dropped (\d+) before recording', log)
    recording = read_bag(bag)
    recorded = int(recording.topics['/imu'].log_time_ns.size) if '/imu' in recording.topics \
        else 0
    sent = sum(p['sent'] for p in published)
    return {'publishers': publishers, 'sent': sent,
            'offered_rate': sum(p['burst'] / p['seconds'] for p in published),
            'recorded': recorded, 'dropped_reported': int(found.group(1)) if found else 0,
            'damage': [str(d) for d in recording.damage], 'end_report': _end_report(log)}


def _await_result(child: subprocess.Popen, result: Path, logger: subprocess.Popen,
                  log_path: Path, budget: float) -> None:
    """Wait for an overload publisher's result; its teardown gets :data:`EXIT_GRACE` s after
    (the figures are written by then). Give up with the logger's state after ``budget`` s."""
    deadline = time.monotonic() + budget
    while child.poll() is None and not result.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    try:
        child.wait(timeout=EXIT_GRACE if result.exists() else 0.1)
    except subprocess.TimeoutExpired:
        if not result.exists():
            alive = 'running' if logger.poll() is None else f'exited {logger.returncode}'
            tail = log_path.read_text()[-2000:]
            raise RuntimeError(f'an overload publisher gave no result in {budget:.0f} s '
                               f'(see its phases on stderr); the logger is {alive}; its log '
                               f'ends:\n{tail}') from None
        child.kill()  # its figures are in: a teardown that hangs does not change them
        child.wait()
    if not result.exists():
        raise RuntimeError(f'an overload publisher exited {child.returncode} with no result '
                           '(see its phases on stderr)')


def _end_report(log: str) -> str:
    lines = [line for line in log.splitlines() if 'wrote ' in line and ' messages to ' in line]
    return lines[-1] if lines else ''


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--flood-rate', type=float, default=10_000.0)
    parser.add_argument('--publishers', type=int, default=2)
    parser.add_argument('--seconds', type=float, default=3.0)
    parser.add_argument('--only', choices=('flood', 'overload'))
    parser.add_argument('--flood-child', type=Path, help=argparse.SUPPRESS)
    parser.add_argument('--overload-child', nargs=2, help=argparse.SUPPRESS)
    argv = sys.argv[1:]
    cut = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    args, ros_args = parser.parse_args(argv[:cut]), argv[cut:]
    if args.flood_child:
        return flood_child(args.flood_rate, args.flood_child, ros_args)
    if args.overload_child:
        index, out = args.overload_child
        return overload_child(int(index), args.seconds, Path(out))
    sys.path.insert(0, str(HERE))
    from harness import emit, isolate_dds
    isolate_dds()
    figures = {}
    if args.only in (None, 'flood'):
        figures['flood'] = flood_figures(args.steps, args.flood_rate)
    if args.only in (None, 'overload'):
        with tempfile.TemporaryDirectory() as tmp:
            figures['overload'] = overload(args.publishers, args.seconds, Path(tmp))
    emit('load', **figures)


if __name__ == '__main__':
    main()
