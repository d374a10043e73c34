# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Helpers shared by the tests (and benchmarks/two_hosts.py); no test module imports another.

``paths`` (the repository, installed executables), ``bags`` (recordings the tests write
and can answer for themselves), ``diagnostics`` and ``peer`` (a test's side of a DDS
node), ``params`` (params files for the graph), ``netns`` (two hosts on one machine) and
``fuzz`` (the count of hypothesis cases). On ``sys.path`` through pytest.ini's ``pythonpath``.
"""
