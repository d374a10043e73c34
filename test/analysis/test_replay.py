# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_analyze --replay reproduces a recorded DDS run bit for bit through the controller's
own pipeline, with the parameters the run recorded, and names the first stamp that differs."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from msm_ros.analysis.replay import recorded_parameters
from msm_ros.apps.analyze import main
from msm_ros.bag.cdr import MAGNETIC_FIELD_TYPE
from msm_ros.bag.reader import read_bag
from support.paths import executable

MOUNT = [0.0, 0.0, 0.7071067811865476, 0.7071067811865476]  # IMU turned 90° about z
REST_SAMPLES = 10
TORQUE_LIMIT = 2e-3
PARAMS = {
    '/**': {'ros__parameters': {'inertia': [10.0, 5.0, 1.0]}},
    '/simulator': {'ros__parameters': {
        'duration': 6.0, 'control_period': 0.1, 'dt': 0.1, 'imu_frame_id': 'imu',
        'sensor_to_body': list(MOUNT), 'gyro_bias': [0.004, -0.002, 0.001],
        'gyro_noise_std': 1e-4, 'seed': 7}},
    '/msm_controller': {'ros__parameters': {
        'gain': 0.1, 'imu_frame_id': 'imu', 'sensor_to_body': list(MOUNT),
        'estimate_bias_at_rest': True, 'rest_bias_samples': REST_SAMPLES,
        'lowpass_cutoff_hz': 3.0, 'slew_rate_limit': 0.05, 'torque_limit': TORQUE_LIMIT,
        'energy_conserving_hold': True, 'hold_period': 0.1, 'hold_step': 0.1}},
}


@pytest.fixture(scope='module')
def recording(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp('replay')
    params = folder / 'params.yaml'
    params.write_text(yaml.safe_dump(PARAMS))
    bag = folder / 'run.mcap'
    subprocess.run([executable('msm_graph'), '--params-file', str(params), '--bag', str(bag)],
                   check=True, capture_output=True, timeout=180)
    return bag


def _replay(bag: Path, out: Path, *extra: str, capsys=None) -> dict:
    assert main([str(bag), '--output', str(out), '--replay', '--no-plots', '--no-csv',
                 *extra]) == 0
    return json.loads((out / 'summary.json').read_text())['replay']


@pytest.mark.dds
def test_replay_of_every_stage_on_reproduces_torques_bit_for_bit(recording, tmp_path):
    [record] = recorded_parameters(read_bag(recording, topics=['/imu']).paths)
    assert record.values['energy_conserving_hold'] is True
    assert record.values['sensor_to_body'] == MOUNT
    result = _replay(recording, tmp_path / 'a')  # the default params file has none of them
    assert result['parameter_records'] == 1
    assert result['matched'] == 61 and result['imu_without_wrench'] == 0
    assert result['mismatches'] == 0 and result['first_mismatch'] is None
    assert result['max_abs_difference'] == 0.0
    wrench = read_bag(recording, topics=['/wrench']).wrench('/wrench')
    norms = np.linalg.norm(wrench.torque, axis=1)
    assert np.all(norms[:REST_SAMPLES] == 0.0)  # the stages really were on: rest bias,
    assert np.all(norms <= TORQUE_LIMIT * (1 + 1e-12))  # the |τ| limit
    assert np.count_nonzero(norms > 0.0) > 40


@pytest.mark.dds
def test_replay_with_changed_parameter_names_first_bad_stamp(recording, tmp_path, capsys):
    # one more rest sample: the first torque after the estimate (stamp 1.0 s) becomes zero
    result = _replay(recording, tmp_path / 'b', '--param', f'rest_bias_samples={REST_SAMPLES + 1}')
    assert result['mismatches'] > 0
    first = result['first_mismatch']
    assert first['stamp_ns'] == REST_SAMPLES * 100_000_000
    assert first['replayed'] == [0.0, 0.0, 0.0] and np.linalg.norm(first['recorded']) > 0.0
    report = capsys.readouterr().out
    assert f'first mismatch at stamp {REST_SAMPLES * 100_000_000} ns' in report
    assert str(first['recorded']) in report


@pytest.mark.dds
def test_parameter_set_mid_run_replays_from_the_right_sample(context, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from msm_ros.nodes.controller import ControllerNode
    from msm_ros.nodes.logger import LoggerNode
    from msm_ros.nodes.runtime import spin_until
    from msm_ros.nodes.simulator import SimulatorNode
    bag = tmp_path / 'changed.mcap'
    logger = LoggerNode(context=context, parameter_overrides=[
        Parameter('output', value=str(bag))])
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter('duration', value=4.0), Parameter('gyro_noise_std', value=1e-4)])
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('slew_rate_limit', value=0.05), Parameter('lowpass_cutoff_hz', value=3.0)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(logger)
    try:
        assert spin_until(executor, lambda: logger.hears(
            '/imu', '/wrench', '/msm_controller/parameters'), 20.0)
        executor.add_node(simulator)
        executor.add_node(controller)
        # the controller's writer matched too (the logger's reader matching is not enough: a
        # record published before the writer sees the reader is lost, volatile)
        assert spin_until(executor, lambda: simulator.steps >= 15
                          and controller.records.publisher.get_subscription_count() > 0, 30.0)
        assert controller.set_parameters([Parameter('gain', value=0.3),
                                          Parameter('torque_limit', value=1e-3)])[0].successful
        assert spin_until(executor, simulator.finished.done, 60.0)
    finally:
        executor.shutdown()
        for node in (logger, controller, simulator):
            node.destroy_node()
    records = recorded_parameters([bag])
    assert [sorted(r.changed) for r in records[1:]] == [['gain'], ['torque_limit']]
    assert records[1].after_stamp_ns == records[2].after_stamp_ns  # the sample answered last:
    assert records[1].after_stamp_ns in (14 * 100_000_000, 15 * 100_000_000)  # or in flight
    result = _replay(bag, tmp_path / 'c')
    assert result['parameter_records'] == 3 and result['mismatches'] == 0
    assert result['matched'] + result['imu_without_wrench'] == 41  # the last may be unsent
    # the same bag with only the first record (the change ignored) differs from there on
    from msm_ros.analysis.replay import replay
    data = read_bag(bag, topics=['/imu', '/wrench'])
    ignored = replay(data.imu('/imu'), data.wrench('/wrench'), parameters={},
                     records=records[:1])
    assert ignored.first_mismatch['stamp_ns'] == records[1].after_stamp_ns + 100_000_000


@pytest.mark.dds
def test_replay_of_magnetorquer_run_reproduces_dipole_and_wrench(tmp_path):
    # msm_graph --magnetorquer through the logger, with the energy-conserving hold from the
    # stamps: the replay feeds the recorded imu/mag samples to on_field and compares both
    bag = tmp_path / 'magnetorquer.mcap'
    subprocess.run([executable('msm_graph'), '--magnetorquer', '--bag', str(bag),
                    '--ros-args', '-p', 'simulator:duration:=10.0',
                    '-p', 'msm_controller:energy_conserving_hold:=true',
                    '-p', 'msm_controller:hold_period:=0.0',
                    '-p', 'msm_controller:hold_step:=0.0'],
                   check=True, capture_output=True, timeout=180, cwd=tmp_path)
    result = _replay(bag, tmp_path / 'a')
    assert result['matched'] == 101 and result['imu_without_wrench'] == 0
    assert result['mismatches'] == 0 and result['max_abs_difference'] == 0.0
    # every recorded field sample is fed, a re-send too (the simulator re-sends the first
    # sample, field and all, when the controller is late to answer it)
    field = read_bag(bag, topics=['/imu/mag']).vectors('/imu/mag', MAGNETIC_FIELD_TYPE)
    assert len(np.unique(field.stamp_ns)) == 101
    assert result['field_samples'] == len(field.stamp_ns)
    dipole = result['dipole']
    assert dipole['matched'] == 101
    summary = json.loads((tmp_path / 'a' / 'summary.json').read_text())
    assert summary['magnetorquer']['dipole_samples'] == 101  # a re-sent dipole counted once
    assert dipole['mismatches'] == 0 and dipole['first_mismatch'] is None
    recorded = read_bag(bag, topics=['/magnetorquer/dipole']).vectors(
        '/magnetorquer/dipole', 'geometry_msgs/msg/Vector3Stamped')
    assert np.count_nonzero(np.linalg.norm(recorded.vector, axis=1) > 0.0) > 90
    # without the field the same bag cannot be reproduced: the field really is used
    other = _replay(bag, tmp_path / 'b', '--field-topic', '/no_such_field')
    assert other['field_samples'] == 0 and other['dipole']['mismatches'] > 90
