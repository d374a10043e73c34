# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Two "hosts" on one machine: network namespaces joined by a veth pair, and the lockstep
run of msm_simulator, msm_controller and msm_logger across them.

Used by test/graph/test_two_hosts.py and benchmarks/two_hosts.py. Everything made here lives in
the namespaces it creates: addresses 10.213.<n>.1/30 and .2/30 on the veth ends, multicast
(DDS discovery) routed over the veth, nothing sent to any address outside them. The
namespaces (and with them the veth pair) are deleted on leaving :func:`two_hosts`, also on
failure.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from support.params import write_params
from support.paths import executable

#: Environment of the processes in the namespaces: default discovery (multicast) over the
#: subnet, and UDP only, so that no byte takes the shared-memory shortcut of one machine.
SUBNET_ENV = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}


def unavailable() -> str | None:
    """Why two namespaces cannot be made here (not root, no iproute2, no netns), or None."""
    if shutil.which('ip') is None:
        return 'iproute2 (the ip command) is not installed'
    if os.geteuid() != 0:
        return 'creating network namespaces needs root'
    probe = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True)
    if probe.returncode != 0:
        return f'ip netns is not usable: {probe.stderr.strip()}'
    return None


def _ip(*args: str, netns: str | None = None) -> None:
    command = ['ip', *(['-n', netns] if netns else []), *args]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f'{" ".join(command)} failed: {done.stderr.strip()}')


@contextlib.contextmanager
def two_hosts() -> Iterator[tuple[str, str]]:
    """Namespaces (a, b) joined by a veth pair, loopback and multicast up; deleted after."""
    tag = f'{os.getpid() % 10000}{int(time.monotonic() * 1000) % 1000}'
    a, b = f'msm{tag}a', f'msm{tag}b'
    subnet = 1 + os.getpid() % 250
    made: list[str] = []
    try:
        for name in (a, b):
            _ip('netns', 'add', name)
            made.append(name)
        _ip('link', 'add', f'v{tag}a', 'netns', a, 'type', 'veth', 'peer', 'name',
            f'v{tag}b', 'netns', b)
        for host, name in enumerate((a, b), start=1):
            dev = f'v{tag}{name[-1]}'
            _ip('link', 'set', 'lo', 'up', netns=name)
            _ip('addr', 'add', f'10.213.{subnet}.{host}/30', 'dev', dev, netns=name)
            _ip('link', 'set', dev, 'up', 'multicast', 'on', netns=name)
            _ip('route', 'add', '224.0.0.0/4', 'dev', dev, netns=name)
        yield a, b
    finally:
        for name in made:
            subprocess.run(['ip', 'netns', 'delete', name], capture_output=True)


def veth_packets(netns: str) -> int:
    """Packets sent through the veth end in ``netns`` so far."""
    done = subprocess.run(['ip', '-n', netns, '-s', '-j', 'link', 'show'], capture_output=True,
                          text=True, check=True)
    return sum(link['stats64']['tx']['packets'] for link in json.loads(done.stdout)
               if link.get('link_type') == 'ether')


#: Report entries that count timing, not physics: answers to re-sends of the first sample
#: (the simulator re-sends it until the controller is up) that arrive late and are dropped,
#: and commands dropped while the graph did not name their publisher yet.
TIMING = frozenset({'stale_replies', 'blocked_commands'})


@dataclass
class Run:
    """One lockstep run: the simulator's summary report, the bag, the simulator's wall
    seconds from start to exit."""

    report: dict
    bag: Path
    wall_s: float  # includes start-up and the wait for the controller

    def state(self) -> dict:
        """The report without the :data:`TIMING` counters: what a deterministic run fixes."""
        return {k: v for k, v in self.report.items() if k not in TIMING}

    def steps_per_s(self) -> float:
        """Lockstep steps per wall second while the loop ran: the imu samples recorded
        after the first over the span of their receipt times in the bag (start-up and
        discovery not counted)."""
        from msm_ros.bag.reader import read_bag
        bag = read_bag(self.bag, topics=['/imu'])
        times = bag.topics['/imu'].log_time_ns[bag.imu().stamp_ns > 0]
        return (times.size - 1) / ((times[-1] - times[0]) * 1e-9)


def _start(prefix: Sequence[str], name: str, args: Sequence[str], log: Path,
           env: dict[str, str]) -> subprocess.Popen:
    with open(log, 'w') as out:
        return subprocess.Popen([*prefix, executable(name), *args], stdout=out,
                                stderr=subprocess.STDOUT, env=env)


def _wait_for(log: Path, text: str, proc: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while text not in log.read_text():
        if proc.poll() is not None or time.monotonic() > end:
            raise AssertionError(f'no {text!r} in {log}:\n{log.read_text()}')
        time.sleep(0.05)


def lockstep_run(folder: Path, *, simulator_netns: str | None = None,
                 controller_netns: str | None = None, duration: float = 100.0) -> Run:
    """Simulator in ``simulator_netns``, controller and logger in ``controller_netns``
    (None: this host, localhost discovery as conftest sets it)."""
    folder.mkdir(parents=True, exist_ok=True)
    # the paper's case gain +0.1 from L(0) = (1, .1, .1), lockstep
    params = str(write_params(folder / 'params.yaml', 0.1, (1.0, 0.1, 0.1), duration))
    bag = folder / 'run.mcap'

    def side(netns: str | None) -> tuple[list[str], dict[str, str]]:
        if netns is None:
            return [], dict(os.environ)
        return ['ip', 'netns', 'exec', netns], {**os.environ, **SUBNET_ENV}

    sim_prefix, sim_env = side(simulator_netns)
    ctl_prefix, ctl_env = side(controller_netns)
    procs: list[subprocess.Popen] = []
    try:
        logger = _start(ctl_prefix, 'msm_logger', [
            '--ros-args', '-p', f'output:={bag}', '-p', 'topics:=[imu, wrench]',
            '-p', 'discovery_period:=0.1'], folder / 'logger.log', ctl_env)
        procs.append(logger)
        # The controller first: the logger subscribes to its wrench before the run starts.
        controller = _start(ctl_prefix, 'msm_controller', ['--ros-args', '--params-file',
                                                           params],
                            folder / 'controller.log', ctl_env)
        procs.append(controller)
        _wait_for(folder / 'logger.log', 'recording /wrench', logger, 60.0)
        time.sleep(0.5)  # the subscription matches the controller's publisher
        # The controller is held (SIGSTOP) while the simulator starts: the simulator re-sends
        # its first sample (the handshake) until the logger has subscribed to /imu too, so
        # the bag holds the whole run whatever discovery across the veth costs on a loaded
        # machine; SIGCONT, and the controller answers the re-sent sample.
        controller.send_signal(signal.SIGSTOP)
        start = time.monotonic()
        simulator = _start(sim_prefix, 'msm_simulator', ['--ros-args', '--params-file',
                                                         params],
                           folder / 'simulator.log', sim_env)
        procs.append(simulator)
        try:
            _wait_for(folder / 'logger.log', 'recording /imu', logger, 60.0)
            time.sleep(1.0)  # the logger's subscription matches the simulator's publisher
        finally:
            controller.send_signal(signal.SIGCONT)
        simulator.wait(timeout=600)
        wall = time.monotonic() - start
        log = (folder / 'simulator.log').read_text()
        assert simulator.returncode == 0, log
        time.sleep(0.5)  # the logger's last drain
        for proc in (controller, logger):
            proc.send_signal(signal.SIGINT)
        for proc in (controller, logger):
            assert proc.wait(timeout=30) == 0, (folder / 'logger.log').read_text()
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    report = json.loads(log.split('summary: ', 1)[1].splitlines()[0])
    return Run(report, bag, wall)
