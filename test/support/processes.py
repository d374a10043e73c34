# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Real node processes for the crash and restart tests: start, wait on events, read bags."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from msm_ros.bag.reader import read_bag
from support.paths import REPO, executable

#: The deployment profile of config/fastdds.xml: a process killed without a goodbye leaves
#: the graph within ~3 s instead of Fast DDS's 20 s. Until then command authority sees two
#: publishers (the dead one and its restart) and commands zero: the tests give it to the
#: processes they kill and restart only once the node that listens to them has logged the
#: dead one gone (:func:`gone`).
SHORT_LEASE = REPO / 'config' / 'fastdds.xml'
MOMENTS = np.array([10.0, 5.0, 1.0])
PERIOD_NS = 100_000_000  # control_period 0.1 s
MS = 1_000_000


class Process:
    """One executable, its output in ``<folder>/<tag>.log``."""

    def __init__(self, folder: Path, tag: str, name: str, *args: str,
                 short_lease: bool = False) -> None:
        self.log = folder / f'{tag}.log'
        env = {**os.environ, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(SHORT_LEASE)} \
            if short_lease else None
        with open(self.log, 'w') as out:
            self.proc = subprocess.Popen([executable(name), *args], stdout=out,
                                         stderr=subprocess.STDOUT, env=env)

    def text(self) -> str:
        return self.log.read_text()

    def signal(self, signum: int) -> None:
        self.proc.send_signal(signum)

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=10)

    def stop(self) -> int:
        """SIGINT and wait: the exit status."""
        self.proc.send_signal(signal.SIGINT)
        return self.proc.wait(timeout=30)

    def wait_for(self, text: str, *, count: int = 1, timeout: float = 60.0,
                 spin: Callable[[], None] | None = None) -> str:
        """Wait until ``text`` is in the log ``count`` times; returns the log."""
        def found() -> bool:
            return self.text().count(text) >= count
        until(found, timeout, spin, f'{count}× {text!r} in {self.log}', self)
        return self.text()

    def dropped(self, topic: str) -> int:
        """The messages of ``topic`` a logger's end report counts lost before recording."""
        found = re.search(rf'dropped \d+ before recording \([^)]*{re.escape(topic)} (\d+)',
                          self.text())
        return 0 if found is None else int(found.group(1))

    def summary(self) -> dict:
        """The simulator's end-of-run report (its ``summary:`` log line)."""
        return json.loads(self.text().split('summary: ', 1)[1].splitlines()[0])


def until(predicate: Callable[[], bool], timeout: float, spin: Callable[[], None] | None,
          what: str, watched: Process | None = None) -> None:
    """Wait (spinning ``spin`` or sleeping 50 ms) until ``predicate()``; fail naming
    ``what`` after ``timeout`` s, or at once when ``watched`` exits first."""
    end = time.monotonic() + timeout
    while not predicate():
        if watched is not None and watched.proc.poll() is not None and not predicate():
            raise AssertionError(f'{watched.log.name} exited before {what}:\n{watched.text()}')
        if time.monotonic() > end:
            log = '' if watched is None else watched.text()
            raise AssertionError(f'no {what} within {timeout} s\n{log}')
        if spin is None:
            time.sleep(0.05)
        else:
            spin()


def gone(listener: Process, topic: str, before: int, spin: Callable[[], None]) -> None:
    """Until ``listener``'s command authority has logged ``no publisher on <topic>`` more
    often than ``before`` times: the killed publisher has left its graph (its lease expired)."""
    listener.wait_for(f'no publisher on {topic}', count=before + 1, spin=spin)


def params_file(path: Path, *, simulator: str = '', controller: str = '') -> str:
    """σ of the paper for both nodes, plus the given YAML lines of each section."""
    def section(lines: str) -> str:
        return ''.join(f'    {line.strip()}\n' for line in lines.strip().splitlines())
    path.write_text('/**:\n  ros__parameters:\n    inertia: [10.0, 5.0, 1.0]\n'
                    '/simulator:\n  ros__parameters:\n' + section(simulator or 'mode: lockstep')
                    + '/msm_controller:\n  ros__parameters:\n'
                    + section(controller or 'gain: 0.1'))
    return str(path)


def logger_args(bag: Path, flush_period: float = 1.0, topics: str = 'imu, wrench'
                ) -> list[str]:
    return ['--ros-args', '-p', f'output:={bag}', '-p', f'topics:=[{topics}]',
            '-p', 'discovery_period:=0.1', '-p', f'flush_period:={flush_period}']


def recorded(bag: Path, topic: str):
    """The topic as flushed so far into the file being written (TopicData), or None."""
    from msm_ros.bag.errors import BagError
    try:
        return read_bag(bag, topics=[topic]).topics.get(topic)
    except BagError:  # nothing readable yet
        return None


def start_recorded_loop(start, params: str, bag: Path, *, short_lease: str = '', **logger
                        ) -> tuple[Process, ...]:
    """Logger, simulator and controller, the logger subscribed to imu and wrench before the
    first step.

    The simulator re-sends its first sample until it is answered, so the controller starts
    once the logger records /imu, and with ``wrench_subscribers`` 3 (simulator, logger, the
    test's :class:`Observer`) it answers nothing before the logger's wrench subscription
    matched. No process is held (SIGSTOP): one held past its lease (:data:`SHORT_LEASE`, 3 s,
    a slow start on a loaded machine) is dropped from the others' graphs while it still counts
    their readers matched, and the logger would never hear it (seen in CI). The process named
    by ``short_lease`` (the one the test kills) runs with :data:`SHORT_LEASE`."""
    log = start('logger', 'msm_logger', *logger_args(bag, **logger))
    simulator = start('simulator', 'msm_simulator', '--ros-args', '--params-file', params,
                      short_lease=short_lease == 'simulator')
    log.wait_for('recording /imu')
    time.sleep(1.0)  # the logger's subscription matches the simulator's publisher
    controller = start('controller', 'msm_controller', '--ros-args', '--params-file', params,
                       '-p', 'wrench_subscribers:=3', short_lease=short_lease == 'controller')
    return log, controller, simulator


class Observer:
    """An in-process node that hears ``imu`` (stamp ns, ω rad/s), to follow a run, and
    subscribes to ``wrench`` (to see a controller's publisher matched)."""

    def __init__(self, context) -> None:
        from geometry_msgs.msg import WrenchStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu
        self.node = Node('crash_observer', context=context)
        self.samples: list[tuple[int, np.ndarray]] = []
        self.wrench_subscription = self.node.create_subscription(  # for its matches only
            WrenchStamped, 'wrench', lambda _msg: None, 10)
        self.node.create_subscription(Imu, 'imu', self._on_imu, QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def _on_imu(self, msg) -> None:
        w = msg.angular_velocity
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self.samples.append((stamp, np.array([w.x, w.y, w.z])))

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.05)

    def latest(self) -> int:
        return self.samples[-1][0] if self.samples else -1

    def wait_for_stamp(self, stamp_ns: int, timeout: float = 60.0,
                       watched: Process | None = None) -> None:
        until(lambda: self.latest() >= stamp_ns, timeout, self.spin,
              f'imu stamped {stamp_ns} ns', watched)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def momentum_sq(omega: np.ndarray) -> np.ndarray:
    """|L|² of the body ω (rows), (N·m·s)²."""
    momentum = np.atleast_2d(omega) * MOMENTS
    return np.einsum('ij,ij->i', momentum, momentum)


def relative_steps(stamps: np.ndarray, omega: np.ndarray) -> dict[int, float]:
    """|Δ|L|²|/|L|² of each sampled step, by the stamp it starts from (only steps whose both
    ends were sampled)."""
    order = np.argsort(stamps, kind='stable')
    stamps, omega = stamps[order], omega[order]
    unique, first = np.unique(stamps, return_index=True)
    sq = momentum_sq(omega[first])
    whole = np.diff(unique) == PERIOD_NS
    change = np.abs(np.diff(sq)) / sq[:-1]
    return dict(zip(unique[:-1][whole].tolist(), change[whole].tolist(), strict=True))


# -- pure: the gap report, the command timeout, the new stream -------------------------------
def write_gap_bag(path: Path, imu_stamps: list[int], wrench_stamps: list[int]) -> Path:
    """A recording of the paper's body at rest-free L = (1, 0.1, 0.1): imu at the given
    stamps (ns), a wrench (zero torque) at the others'."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    from msm_ros.bag.writer import BagWriter
    imu, wrench = Imu(), WrenchStamped()
    imu.header.frame_id = wrench.header.frame_id = 'body'
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = 0.1, 0.02, 0.1
    with BagWriter(path, compression='none') as writer:
        channels = {'imu': writer.add_channel('/imu', 'sensor_msgs/msg/Imu'),
                    'wrench': writer.add_channel('/wrench', 'geometry_msgs/msg/WrenchStamped')}
        events = sorted([(ns, 'imu') for ns in imu_stamps]
                        + [(ns, 'wrench') for ns in wrench_stamps])
        for ns, kind in events:
            msg = imu if kind == 'imu' else wrench
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            writer.write(channels[kind], serialize_message(msg), ns, ns)
    return path
