# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The space environment through DDS: a decaying TLE stops the orbit cleanly (an ERROR on
/diagnostics names the reason, imu/mag carries no sample after it, never a NaN); a
magnetorquer run on a TLE orbit in IGRF-14 with gravity gradient is recorded and replayed."""

from __future__ import annotations

import json
import math
import subprocess
from datetime import timedelta

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import MagneticField

from msm_ros.apps.analyze import main as analyze
from msm_ros.bag.cdr import MAGNETIC_FIELD_TYPE
from msm_ros.bag.reader import read_bag
from msm_ros.environment.orbit import ISS_LIKE_TLE, TleOrbit
from msm_ros.nodes.simulator import SimulatorNode
from support.diagnostics import first_status
from support.paths import executable
from support.space import decaying_tle

pytestmark = pytest.mark.dds


def test_decay_mid_run_is_a_diagnostics_error_no_nan_on_mag(context):
    tle = decaying_tle()
    epoch = TleOrbit(tle).start + timedelta(seconds=25300.0)  # SGP4 error 6 at ~25360 s
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter('actuation', value='magnetorquer'), Parameter('mode', value='realtime'),
        Parameter('orbit', value='tle'), Parameter('tle', value=list(tle)),
        Parameter('epoch', value=epoch.isoformat()), Parameter('control_period', value=10.0),
        Parameter('dt', value=10.0), Parameter('real_time_factor', value=100.0)])
    peer = rclpy.create_node('space_peer', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(simulator)
    executor.add_node(peer)
    fields: list[MagneticField] = []
    diagnostics: list[DiagnosticArray] = []
    peer.create_subscription(MagneticField, 'imu/mag', fields.append,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    peer.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    try:
        status = first_status(executor, diagnostics,
                              lambda v: v['level'] == 2 and 'orbit stopped' in v['message'],
                              timeout=30.0)
        assert 'decayed' in status['message'] and status['orbit'] == 'stopped'
        assert simulator.core.orbit_stopped is not None
        assert fields, 'no imu/mag before the decay'
        assert all(math.isfinite(v) for f in fields for v in (
            f.magnetic_field.x, f.magnetic_field.y, f.magnetic_field.z))
        assert max(f.header.stamp.sec for f in fields) <= 60  # none after the stop
    finally:
        executor.shutdown()
        peer.destroy_node()
        simulator.destroy_node()


def test_tle_igrf_magnetorquer_run_replays_bit_for_bit(tmp_path):
    bag = tmp_path / 'space.mcap'
    tle = json.dumps(list(ISS_LIKE_TLE))
    subprocess.run([executable('msm_graph'), '--magnetorquer', '--bag', str(bag),
                    '--ros-args', '-p', 'simulator:duration:=10.0',
                    '-p', 'simulator:orbit:=tle', '-p', f'simulator:tle:={tle}',
                    '-p', 'simulator:field_model:=igrf',
                    '-p', 'simulator:gravity_gradient:=true'],
                   check=True, capture_output=True, timeout=180, cwd=tmp_path)
    assert analyze([str(bag), '--output', str(tmp_path / 'a'), '--replay', '--no-plots',
                    '--no-csv']) == 0
    replay = json.loads((tmp_path / 'a' / 'summary.json').read_text())['replay']
    field = read_bag(bag, topics=['/imu/mag']).vectors('/imu/mag', MAGNETIC_FIELD_TYPE)
    assert np.unique(field.stamp_ns).size == 101  # the samples, each fed (a re-send too)
    assert replay['field_samples'] == field.stamp_ns.size and replay['mismatches'] == 0
    assert replay['dipole']['matched'] == 101 and replay['dipole']['mismatches'] == 0
