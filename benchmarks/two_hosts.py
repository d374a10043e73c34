# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Lockstep steps per second across two "hosts" (network namespaces joined by a veth pair,
multicast discovery, UDP only) against one host, in the same run:

    sudo .venv/bin/python benchmarks/two_hosts.py [--steps 3000] [--repeats 3]

Each repeat runs the same lockstep case (simulator, controller, logger; the pieces of
test/graph/test_two_hosts.py, from test/support/netns.py) on one host with the default
transports, on one host with UDP only, and across the namespaces; steps/s counts the loop
only (imu receipt times in the bag), and every run's summary (less the stale-reply count, a
timing counter) must equal the first one's bit for bit. Needs root and iproute2. Prints
``RESULT {json}`` with the medians; nothing is asserted on times.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test'))
import harness
from support import netns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--repeats', type=int, default=3)
    options = parser.parse_args()
    reason = netns.unavailable()
    if reason is not None:
        sys.exit(f'two_hosts: {reason}')
    duration = options.steps * 0.1
    rates: dict[str, list[float]] = {'one_host': [], 'one_host_udp': [], 'two_hosts': []}
    reference = None
    with tempfile.TemporaryDirectory() as folder, netns.two_hosts() as (a, b):
        for repeat in range(options.repeats):
            for name in rates:
                udp = name == 'one_host_udp'
                saved = os.environ.get('FASTDDS_BUILTIN_TRANSPORTS')
                if udp:
                    os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
                try:
                    hosts = (a, b) if name == 'two_hosts' else (None, None)
                    run = netns.lockstep_run(Path(folder) / f'{name}_{repeat}',
                                             simulator_netns=hosts[0],
                                             controller_netns=hosts[1], duration=duration)
                finally:
                    if udp:
                        os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS')
                        if saved is not None:
                            os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = saved
                reference = reference or run.state()
                if run.state() != reference:
                    differ = {k: (reference.get(k), v) for k, v in run.state().items()
                              if reference.get(k) != v}
                    sys.exit(f'two_hosts: {name} run {repeat} differs from the first run: '
                             f'{differ}')
                rates[name].append(run.steps_per_s())
                print(f'{name} #{repeat}: {rates[name][-1]:.0f} steps/s', file=sys.stderr)
    medians = {name: round(statistics.median(values)) for name, values in rates.items()}
    harness.emit('two_hosts', steps=options.steps, repeats=options.repeats,
                 steps_per_s=medians,
                 two_hosts_over_one_host=round(medians['two_hosts'] / medians['one_host'], 3),
                 identical_runs=True)


if __name__ == '__main__':
    main()
