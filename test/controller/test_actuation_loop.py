# SPDX-License-Identifier: Apache-2.0
"""The actuation modes closed without ROS: the controller's pipeline, the allocator's stage and
the simulator's body in lockstep, as the nodes run them (msm_ros.controller.core,
allocation_stage, simulation), for the paper's case 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msm_ros.allocator.core import AllocatorCore
from msm_ros.allocator.parameters import allocator_specs
from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.field import FieldFault
from msm_ros.controller.parameters import controller_specs
from msm_ros.law.convergence import alignment_angles
from msm_ros.servo.magnetorquer import BDot
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.actuators import CommandFault
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs

E = math.radians(30.0)
PYRAMID = {'joints': ['w1', 'w2', 'w3', 'w4'],
           'actuator_axes': [math.cos(E), 0.0, -math.cos(E), 0.0,
                             0.0, math.cos(E), 0.0, -math.cos(E),
                             math.sin(E), math.sin(E), math.sin(E), math.sin(E)],
           'actuator_limits': [10.0]}


def loop(duration: float, *, controller=None, simulator=None, allocator=None,
         fail=None) -> tuple[SimulatorCore, ControllerCore, np.ndarray]:
    """Lockstep: sample → controller → (allocator) → body; ``fail(t)`` → available mask."""
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), controller))
    body = SimulatorCore(parse_parameters(simulator_specs(), {'duration': duration,
                                                              **(simulator or {})}),
                         lockstep=True)
    stage = None if allocator is None else AllocatorCore(
        parse_parameters(allocator_specs(), allocator))
    momenta = [body.plant.momentum]
    now = 0.0
    while not body.done:
        field = body.measure_field()
        sample = body.measure()
        if field is not None:
            servo.on_field(sample.stamp_ns, 'body', field, now=now)
        reply = servo.on_sample(sample.stamp_ns, 'body', sample.omega, now=now)
        assert reply.action is Action.PUBLISH
        if body.actuation == 'magnetorquer':
            torque, reason = body.take_dipole('body', reply.dipole)
        elif stage is not None:
            if fail is not None:
                stage.configure(parse_parameters(allocator_specs(), {
                    **allocator, 'available': fail(sample.stamp_ns / 1e9)}))
            commands = stage.on_wrench('body', reply.torque, now=now).commands
            torque, reason = body.joint_torque(stage.joints, commands)
        else:
            torque, reason = reply.torque, ''
        assert torque is not None, reason
        body.step(torque)
        momenta.append(body.plant.momentum)
        now += 1e-3
    return body, servo, np.array(momenta)


def norm(body: SimulatorCore) -> float:
    return float(np.linalg.norm(body.plant.momentum))


def final_angle(body: SimulatorCore) -> float:
    return float(np.degrees(alignment_angles(body.plant.momentum[None, :],
                                             body.plant.inertia, 2))[0])


@pytest.fixture(scope='module')
def wrench_path():
    return loop(300.0)


def test_case_1_via_allocator_ends_at_wrench_path_momentum(wrench_path):
    reference, _, _ = wrench_path
    motors, _, _ = loop(300.0, simulator={'actuation': 'motors', **PYRAMID}, allocator=PYRAMID)
    assert abs(norm(motors) - norm(reference)) < 1e-9
    assert motors.motors.clipped == 0 and not any(motors.command_faults.values())


def test_one_of_four_failing_mid_run_still_converges(wrench_path):
    reference, _, _ = wrench_path
    failing, _, _ = loop(300.0, simulator={'actuation': 'motors', **PYRAMID}, allocator=PYRAMID,
                         fail=lambda t: [True, t < 100.0, True, True])
    assert abs(norm(failing) - norm(reference)) < 1e-9  # the other three deliver the same τ


def test_plant_mounting_error_changes_the_applied_torque(wrench_path):
    reference, _, _ = wrench_path
    tilted = dict(PYRAMID, actuator_axes=[v * 1.05 for v in PYRAMID['actuator_axes']])
    mounted, _, _ = loop(300.0, simulator={'actuation': 'motors', **tilted}, allocator=PYRAMID)
    assert abs(norm(mounted) - norm(reference)) > 1e-6  # 5 % stronger wheels: another path


def test_magnetorquer_case_1_converges_with_h_kept():
    options = {'actuation': 'magnetorquer'}
    body, servo, momenta = loop(1500.0, controller={**options, 'hold_period': 0.5},
                                simulator={**options, 'control_period': 0.5, 'dt': 0.5})
    energy = body.plant.inertia.hamiltonian(momenta)
    assert final_angle(body) < 1.0  # t(1°) ≈ 1040 s with magnetorquers (docs/actuation.md)
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-3  # the zero-order-hold drift only
    assert servo.magnetorquer.counts[FieldFault.STALE] == 0
    assert not any(body.command_faults.values())


def test_magnetorquer_hold_from_stamps_keeps_h_to_round_off():
    # hold period and step 0: taken from the stamps (0.1 s, the simulator's dt); the first
    # sample has no previous stamp and is held plainly, every later one does no work
    plain, _, plain_momenta = loop(300.0, controller={'actuation': 'magnetorquer'},
                                   simulator={'actuation': 'magnetorquer'})
    options = {'actuation': 'magnetorquer', 'energy_conserving_hold': True,
               'hold_period': 0.0, 'hold_step': 0.0}
    body, servo, momenta = loop(300.0, controller=options,
                                simulator={'actuation': 'magnetorquer'})
    energy = body.plant.inertia.hamiltonian(momenta)
    assert np.max(np.abs(np.diff(energy[1:]))) <= 1e-14 * energy[0]
    plain_energy = plain.plant.inertia.hamiltonian(plain_momenta)
    assert np.max(np.abs(np.diff(plain_energy[1:]))) > 1e3 * np.max(np.abs(np.diff(energy[1:])))
    assert abs(final_angle(body) - final_angle(plain)) <= 1e-3 * final_angle(plain)
    assert servo.magnetorquer.counts[FieldFault.STALE] == 0


def test_magnetorquer_torque_is_workless_and_normal_to_true_b():
    body = SimulatorCore(parse_parameters(simulator_specs(), {'actuation': 'magnetorquer'}),
                         lockstep=True)
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(),
                                                           {'actuation': 'magnetorquer'}))
    field = body.measure_field()
    sample = body.measure()
    servo.on_field(sample.stamp_ns, 'body', field, now=0.0)
    reply = servo.on_sample(sample.stamp_ns, 'body', sample.omega, now=0.0)
    torque, _ = body.take_dipole('body', reply.dipole)
    omega, b = np.array(sample.omega), np.array(body.true_field)
    tau = np.array(torque)
    assert np.linalg.norm(tau) > 0.0
    assert abs(tau @ omega) <= 1e-12 * np.linalg.norm(tau) * np.linalg.norm(omega)
    assert abs(tau @ b) <= 1e-12 * np.linalg.norm(tau) * np.linalg.norm(b)
    np.testing.assert_allclose(tau, reply.torque, rtol=1e-12)  # exact field: what it expects


def test_a_field_measurement_error_becomes_a_torque_error():
    options = {'actuation': 'magnetorquer'}
    body = SimulatorCore(parse_parameters(simulator_specs(), {**options,
                                                              'mag_bias': [5e-6, 0.0, 0.0]}),
                         lockstep=True)
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), options))
    field = body.measure_field()
    sample = body.measure()
    servo.on_field(sample.stamp_ns, 'body', field, now=0.0)
    reply = servo.on_sample(sample.stamp_ns, 'body', sample.omega, now=0.0)
    applied, _ = body.take_dipole('body', reply.dipole)
    assert np.linalg.norm(np.subtract(applied, reply.torque)) > 1e-3 * np.linalg.norm(applied)


def test_no_field_sample_gives_zero_dipole_and_an_error():
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(),
                                                           {'actuation': 'magnetorquer'}))
    reply = servo.on_sample(1, 'body', (0.1, 0.02, 0.1), now=0.0)
    assert reply.dipole == (0.0, 0.0, 0.0) and reply.torque == (0.0, 0.0, 0.0)
    level, message, values = servo.diagnostics(1.0)
    assert level == 2 and 'imu/mag' in message and dict(values)['rejected field_stale'] == '1'


def test_resend_repeats_the_dipole_and_watchdog_zeroes_it():
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(),
                                                           {'actuation': 'magnetorquer'}))
    servo.on_field(1, 'body', (2e-5, -1e-5, 3e-5), now=0.0)
    first = servo.on_sample(1, 'body', (0.1, 0.02, 0.1), now=0.0)
    again = servo.on_sample(1, 'body', (0.1, 0.02, 0.1), now=0.01)
    assert again.action is Action.RESEND and again.dipole == first.dipole != (0.0, 0.0, 0.0)
    zero = servo.poll(10.0)
    assert zero.action is Action.ZERO and zero.dipole == (0.0, 0.0, 0.0)


def test_a_bad_joint_command_is_counted_by_the_simulated_body():
    body = SimulatorCore(parse_parameters(simulator_specs(), {'actuation': 'motors'}),
                         lockstep=True)
    torque, reason = body.joint_torque([], [0.1, 0.2])
    assert torque is None and 'needs 3 efforts' in reason
    assert body.command_faults[CommandFault.WRONG_LENGTH] == 1


def test_bdot_option_dissipates_h_where_the_msm_keeps_it():
    # bdot_gain > 0: m = −k dB/dt from successive imu/mag samples instead of the MSM
    options = {'actuation': 'magnetorquer', 'initial_angular_momentum': [0.1, 0.1, 1.0]}
    msm, _, msm_momenta = loop(300.0, controller={'actuation': 'magnetorquer'},
                               simulator=options)
    bdot, servo, momenta = loop(300.0, controller={'actuation': 'magnetorquer',
                                                   'bdot_gain': 1e7}, simulator=options)
    energy = bdot.plant.inertia.hamiltonian(momenta)
    assert energy[-1] < 0.5 * energy[0]  # detumbled
    assert np.max(energy) <= energy[0] * (1 + 1e-9)
    assert np.all(np.asarray(servo.magnetorquer.dipole) != 0.0)
    msm_energy = msm.plant.inertia.hamiltonian(msm_momenta)
    assert np.max(np.abs(msm_energy / msm_energy[0] - 1.0)) < 1e-2
    # the same as the pure B-dot law on the same field samples
    law = BDot(1e7)
    body = SimulatorCore(parse_parameters(simulator_specs(), {**options, 'duration': 0.3}),
                         lockstep=True)
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), {
        'actuation': 'magnetorquer', 'bdot_gain': 1e7}))
    for step in range(3):
        field = body.measure_field()
        sample = body.measure()
        servo.on_field(sample.stamp_ns, 'body', field, now=0.1 * step)
        reply = servo.on_sample(sample.stamp_ns, 'body', sample.omega, now=0.1 * step)
        expected = law.command(field, sample.stamp_ns / 1e9)
        assert reply.dipole == tuple(expected.dipole.tolist())
        assert reply.torque == tuple(expected.torque.tolist())
        torque, _ = body.take_dipole('body', reply.dipole)
        body.step(torque)
    assert reply.dipole != (0.0, 0.0, 0.0)
