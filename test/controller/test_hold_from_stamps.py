# SPDX-License-Identifier: Apache-2.0
"""The energy-conserving hold with its period taken from the sample stamps (hold_period 0)
instead of a parameter matched to the simulator by hand (msm_ros.controller.core)."""

from __future__ import annotations

import numpy as np

from msm_ros.controller.core import ControllerCore
from msm_ros.controller.parameters import controller_specs
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs


def energies(controller: dict, period: float = 0.3, duration: float = 300.0) -> np.ndarray:
    """H/H₀ of paper case 1 per sample, in lockstep with control period and step ``period``."""
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), controller))
    body = SimulatorCore(parse_parameters(simulator_specs(), {
        'duration': duration, 'control_period': period, 'dt': period}), lockstep=True)
    values = [body.plant.inertia.hamiltonian(body.plant.momentum)]
    while not body.done:
        sample = body.measure()
        body.step(servo.on_sample(sample.stamp_ns, 'body', sample.omega, now=0.0).torque)
        values.append(body.plant.inertia.hamiltonian(body.plant.momentum))
    energy = np.array(values)
    return energy / energy[0]


def drift(controller: dict) -> float:
    return float(np.max(np.abs(energies(controller) - 1.0)))


def test_hold_from_stamps_equals_hand_matched_beats_mismatched():
    hold = {'energy_conserving_hold': True}
    assert drift({**hold, 'hold_period': 0.3, 'hold_step': 0.3}) < 1e-13  # matched by hand
    from_stamps = energies({**hold, 'hold_period': 0.0, 'hold_step': 0.0})
    # 0.1 s set by hand for a 0.3 s simulator: 2.2e-4
    mismatched = drift({**hold, 'hold_period': 0.1, 'hold_step': 0.1})
    # the first sample has no interval and is held plain (5e-6 here); from then on H is kept
    assert np.max(np.abs(from_stamps[1:] / from_stamps[1] - 1.0)) < 1e-13
    assert np.max(np.abs(from_stamps - 1.0)) < 0.05 * mismatched < 0.05 * drift({})


def test_first_sample_of_a_stream_is_held_plain():
    servo = ControllerCore.from_parameters(parse_parameters(controller_specs(), {
        'energy_conserving_hold': True, 'hold_period': 0.0}))
    omega = (0.1, 0.02, 0.1)
    first = servo.on_sample(1, 'body', omega, now=0.0).torque
    np.testing.assert_allclose(first, servo.law.torque(np.array(omega)), rtol=1e-15)
