# SPDX-License-Identifier: Apache-2.0
"""The three actuation modes through DDS: msm_graph with the allocator in the loop or with
magnetorquers, and an actuator failing mid-run while the nodes spin."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from msm_ros.nodes.allocator import AllocatorNode
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import SimulatorNode

pytestmark = pytest.mark.dds

E = math.radians(30.0)
PYRAMID = {'joints': ['w1', 'w2', 'w3', 'w4'],
           'actuator_axes': [math.cos(E), 0.0, -math.cos(E), 0.0,
                             0.0, math.cos(E), 0.0, -math.cos(E),
                             math.sin(E), math.sin(E), math.sin(E), math.sin(E)],
           'actuator_limits': [10.0]}  # far above the case's 0.01 N·m: nothing saturates
CASE_1 = {'inertia': [10.0, 5.0, 1.0]}


def graph(tmp_path, name: str, *flags: str, params: dict | None = None,
          **simulator) -> dict:
    """Run ``msm_graph`` (module form: the working tree's) and return its summary."""
    out = tmp_path / f'{name}.json'
    args = [sys.executable, '-m', 'msm_ros.nodes.graph', '--no-record', '--summary-json',
            str(out), *flags]
    if params is not None:
        path = tmp_path / f'{name}.yaml'
        path.write_text(json.dumps({'/**': {'ros__parameters': params}}))  # YAML ⊃ JSON
        args += ['--params-file', str(path)]
    args.append('--ros-args')
    for key, value in simulator.items():
        args += ['-p', f'simulator:{key}:={value}']
    result = subprocess.run(args, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    return json.loads(out.read_text())


def test_case_1_via_allocator_reaches_wrench_path_momentum(tmp_path):
    """Paper case 1 (σ = (10, 5, 1) kg·m², 2kC' = 0.1 s, L(0) = (1, .1, .1) N·m·s), 300 s."""
    params = {**CASE_1, 'gain': 0.1, 'initial_angular_momentum': [1.0, 0.1, 0.1],
              'duration': 300.0}
    wrench = graph(tmp_path, 'wrench', params=params)
    motors = graph(tmp_path, 'motors', '--allocator', params={**params, **PYRAMID})
    assert motors['steps'] == wrench['steps'] == 3000
    assert motors['missed_replies'] == 0 and not any(motors['rejected_commands'].values())
    assert abs(motors['momentum_norm'] - wrench['momentum_norm']) < 1e-9
    assert motors['momentum_norm'] - 1.02 ** 0.5 > 0.02  # it did move: |L| grows (gain > 0)


def test_magnetorquer_case_1_through_dds_converges_with_h_kept(tmp_path):
    summary = graph(tmp_path, 'magnetorquer', '--magnetorquer', duration=1500.0)
    assert summary['steps'] == 15000 and summary['missed_replies'] == 0
    assert not any(summary['rejected_commands'].values())
    assert summary['alignment_deg'] < 1.0  # t(1°) ≈ 1040 s (docs/actuation.md)
    assert abs(summary['relative_energy_drift']) < 1e-4  # the zero-order-hold drift only


def test_one_of_four_failing_mid_run_still_converges(context):
    """The three nodes in one executor; wheel w2 fails at t = 200 s (``available`` set on
    the running allocator), the run goes on to 800 s (t(1°) ≈ 508 s unfailed)."""
    shared = [Parameter(name, value=value) for name, value in PYRAMID.items()]
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        *shared, Parameter('actuation', value='motors'), Parameter('duration', value=800.0),
        Parameter('inertia', value=[10.0, 5.0, 1.0])])
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('inertia', value=[10.0, 5.0, 1.0])])
    allocator = AllocatorNode(context=context, parameter_overrides=shared)
    executor = SingleThreadedExecutor(context=context)
    for node in (simulator, controller, allocator):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: simulator.steps >= 2000, 120.0)
        before = allocator.core.last.commands.copy()
        result = allocator.set_parameters([Parameter('available',
                                                     value=[True, False, True, True])])[0]
        assert result.successful, result.reason
        assert spin_until(executor, simulator.finished.done, 300.0)
    finally:
        executor.shutdown()
    after = allocator.core.last
    assert before[1] != 0.0 and after.commands[1] == 0.0 and after.unavailable == (1,)
    np.testing.assert_allclose(after.delivered, after.requested, rtol=0.0, atol=1e-15)
    summary = simulator.summary(0.1)
    assert simulator.missed_replies == 0
    assert summary.as_dict()['alignment_deg'] < 1.0


def test_recorded_magnetorquer_run_gets_dipole_and_field_plot(tmp_path):
    bag = tmp_path / 'magnetorquer.mcap'
    subprocess.run([sys.executable, '-m', 'msm_ros.nodes.graph', '--magnetorquer', '--bag',
                    str(bag), '--ros-args', '-p', 'simulator:duration:=20.0'],
                   capture_output=True, text=True, timeout=300, cwd=tmp_path, check=True)
    result = subprocess.run([sys.executable, '-m', 'msm_ros.apps.analyze', str(bag), '-o',
                             str(tmp_path / 'out'), '--no-progress', '--no-csv'],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert summary['magnetorquer']['dipole_samples'] == summary['samples'] == 201
    assert 1.0 < summary['magnetorquer']['peak_dipole_component'] < 100.0  # A·m², case 1
    low, high = summary['magnetorquer']['field_norm_range_T']
    assert 2.4e-5 < low <= high < 4.6e-5  # the LEO field of the defaults
    assert (tmp_path / 'out' / 'magnetorquer.png').stat().st_size > 10_000
    bdot = summary['magnetorquer']['bdot']  # B-dot from the same start dissipates H ...
    assert bdot['final_relative_energy_change'] < -0.01
    msm = abs(bdot['msm_final_relative_energy_change'])  # ... the MSM keeps it (ZOH drift)
    assert msm < 1e-3 and msm < 0.01 * abs(bdot['final_relative_energy_change'])
    assert (tmp_path / 'out' / 'bdot.png').stat().st_size > 10_000


def test_recorded_allocator_run_reports_commands_and_saturation(tmp_path):
    """Limits of 5e-4 units, about half the case's peak command: the common factor saturates."""
    bag = tmp_path / 'motors.mcap'
    params = tmp_path / 'limits.yaml'
    params.write_text(json.dumps({'/**': {'ros__parameters': {
        **CASE_1, **PYRAMID, 'actuator_limits': [5e-4]}}}))
    subprocess.run([sys.executable, '-m', 'msm_ros.nodes.graph', '--allocator', '--bag',
                    str(bag), '--params-file', str(params), '--ros-args', '-p',
                    'simulator:duration:=20.0', '-p', 'msm_controller:gain:=0.1'],
                   capture_output=True, text=True, timeout=300, cwd=tmp_path, check=True)
    result = subprocess.run([sys.executable, '-m', 'msm_ros.apps.analyze', str(bag), '-o',
                             str(tmp_path / 'out'), '--no-progress', '--no-csv',
                             '--params-file', str(params), '--gain', '0.1'],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    motors = json.loads((tmp_path / 'out' / 'summary.json').read_text())['motors']
    assert motors['joints'] == PYRAMID['joints'] and motors['samples'] == 201
    assert motors['peak_utilisation'] == pytest.approx(1.0, abs=1e-12)  # never above
    assert 0 < motors['saturated_samples'] < 201
    assert max(motors['peak_command']) <= 5e-4
    assert (tmp_path / 'out' / 'motors.png').stat().st_size > 10_000


def _peer_of(simulator: SimulatorNode, context, message_type, topic: str):
    """A node publishing ``message_type`` on ``topic`` and hearing imu, in one executor with
    the simulator; returns (executor, publisher, received imu stamps in ns)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu

    from msm_ros.nodes.conversions import stamp_to_ns
    peer = rclpy.create_node('command_peer', context=context)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    stamps: list[int] = []
    peer.create_subscription(Imu, 'imu', lambda m: stamps.append(stamp_to_ns(m.header.stamp)),
                             reliable)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(simulator)
    executor.add_node(peer)
    publisher = peer.create_publisher(message_type, topic, reliable)
    assert spin_until(executor, lambda: bool(stamps) and publisher.get_subscription_count(),
                      30.0)
    return executor, publisher, stamps


def test_joint_command_of_wrong_length_is_counted_not_stepped(context):
    from sensor_msgs.msg import JointState

    from msm_ros.nodes.conversions import stamp_from_ns
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter('actuation', value='motors'), Parameter('lockstep_timeout', value=30.0)])
    executor, publisher, stamps = _peer_of(simulator, context, JointState, 'joint_commands')
    try:
        command = JointState(name=['motor_x', 'motor_y'], effort=[0.1, 0.2])
        command.header.stamp = stamp_from_ns(stamps[-1])
        publisher.publish(command)
        assert spin_until(executor, lambda: simulator.report(simulator.summary())[
            'rejected_commands']['wrong_length'] == 1, 10.0)
        assert simulator.steps == 0  # nothing applied, the sample still awaited
        command = JointState(name=['motor_z', 'motor_x', 'motor_y'], effort=[0.0, 1e-3, 0.0])
        command.header.stamp = stamp_from_ns(stamps[-1])
        publisher.publish(command)
        assert spin_until(executor, lambda: simulator.steps == 1, 10.0)
    finally:
        executor.shutdown()


def test_dipole_from_second_source_is_counted_not_stepped(context):
    from geometry_msgs.msg import Vector3Stamped

    from msm_ros.nodes.conversions import stamp_from_ns
    simulator = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter('actuation', value='magnetorquer'), Parameter('lockstep_timeout', value=30.0)])
    executor, publisher, stamps = _peer_of(simulator, context, Vector3Stamped,
                                           'magnetorquer/dipole')
    try:
        def dipole(frame: str, stamp: int) -> Vector3Stamped:
            msg = Vector3Stamped()
            msg.header.stamp, msg.header.frame_id = stamp_from_ns(stamp), frame
            msg.vector.x = 10.0
            return msg
        publisher.publish(dipole('magnetometer', stamps[-1]))  # another frame
        publisher.publish(dipole('body', stamps[-1] + 1))  # a stamp nobody awaits
        assert spin_until(executor, lambda: simulator.lockstep.stale == 1 and simulator.report(
            simulator.summary())['rejected_commands']['wrong_frame'] == 1, 10.0)
        assert simulator.steps == 0
        publisher.publish(dipole('body', stamps[-1]))
        assert spin_until(executor, lambda: simulator.steps == 1, 10.0)
        b = np.array(simulator.core.true_field)
        assert np.linalg.norm(b) > 2e-5 and simulator.core.dipole == (10.0, 0.0, 0.0)
    finally:
        executor.shutdown()
