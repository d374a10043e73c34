# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Two hosts: simulator in one network namespace, controller and logger in another, joined
by a veth pair, default discovery (multicast over the subnet, UDP only): the lockstep run is
bit-identical to the same run on one host. Skips, saying why, where namespaces cannot be
made (not root, no iproute2)."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.bag.reader import read_bag
from support import netns

pytestmark = pytest.mark.dds
DURATION = 300.0  # 3000 lockstep steps


@pytest.fixture
def hosts():
    reason = netns.unavailable()
    if reason is not None:
        pytest.skip(f'two hosts need network namespaces: {reason}')
    with netns.two_hosts() as pair:
        yield pair


def _run_messages(stamps: np.ndarray, values: np.ndarray, end_ns: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The messages of the lockstep run by stamp, the first of each (the simulator re-sends
    its first sample until the controller answers), sorted; not the controller's watchdog
    zero torques, stamped with the wall clock."""
    unique, first = np.unique(stamps, return_index=True)
    keep = unique <= end_ns
    return unique[keep], values[first[keep]]


def test_lockstep_across_two_hosts_is_bit_identical_to_one(hosts, tmp_path):
    a, b = hosts
    one = netns.lockstep_run(tmp_path / 'one_host', duration=DURATION)
    sent = netns.veth_packets(a)
    two = netns.lockstep_run(tmp_path / 'two_hosts', simulator_netns=a, controller_netns=b,
                             duration=DURATION)
    # every sample crossed the veth (UDP only): at least one packet a step
    assert netns.veth_packets(a) - sent >= round(DURATION / 0.1)
    steps = round(DURATION / 0.1)
    assert one.report['steps'] == two.report['steps'] == steps
    assert two.report['missed_replies'] == 0
    assert two.state() == one.state()  # final state, energy audit, counters: every bit

    end_ns = round(DURATION * 1e9)
    one_bag, two_bag = read_bag(one.bag), read_bag(two.bag)
    assert one_bag.damage == two_bag.damage == []
    # the logger subscribed to both topics before the first step: it hears every wrench, and
    # nearly every imu (a reliable keep-last-10 writer may overwrite a sample the logger has
    # not acknowledged yet when a loaded machine delays it)
    for kind, field, least in (('imu', 'angular_velocity', steps * 9 // 10),
                               ('wrench', 'torque', steps + 1)):
        series = getattr(one_bag, kind)(), getattr(two_bag, kind)()
        (stamps1, values1), (stamps2, values2) = (
            _run_messages(s.stamp_ns, getattr(s, field), end_ns) for s in series)
        common, at1, at2 = np.intersect1d(stamps1, stamps2, return_indices=True)
        assert common.size >= least and common[-1] == end_ns, (
            f'{kind}: one host recorded {stamps1.size}, two hosts {stamps2.size}, '
            f'{common.size} stamps in common')
        np.testing.assert_array_equal(values1[at1], values2[at2])
    print(f'\none host {one.steps_per_s():.0f} steps/s, two hosts '
          f'{two.steps_per_s():.0f} steps/s (benchmarks/two_hosts.py measures it)')


def test_two_hosts_unavailable_without_iproute2_or_root_say_why(monkeypatch):
    monkeypatch.setattr(netns.shutil, 'which', lambda name: None)
    assert netns.unavailable() == 'iproute2 (the ip command) is not installed'
    monkeypatch.setattr(netns.shutil, 'which', lambda name: '/usr/sbin/ip')
    monkeypatch.setattr(netns.os, 'geteuid', lambda: 1000)
    assert netns.unavailable() == 'creating network namespaces needs root'
