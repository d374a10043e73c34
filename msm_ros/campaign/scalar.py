# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The reference runner: each case through the scalar core the nodes run, one body at a time.

:func:`run_scalar` builds per :class:`~msm_ros.campaign.schema.Case` the simulator's body and
the controller's pipeline from node parameters (:data:`PARAMETERS`: case field → parameters, so
the nodes' validators apply; the space fields go to the simulator only) and closes the loop as
lockstep does, the command held over each period (eq. MPdotL with the zero-order hold of eq.
tau.servo.L). Faithful, not fast: the baseline of the batch engine. Field mapping, latency and
results: docs/campaigns.md (The two engines).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from msm_ros.campaign.schema import ALIGNED_DEG, RESULT_FIELDS, SPACE_FIELDS, Case
from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.parameters import check_controller, controller_specs
from msm_ros.law.convergence import alignment_angles, settling_time
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from msm_ros.units import NS_PER_S

__all__ = ['PARAMETERS', 'simulator_overrides', 'controller_overrides', 'node_values',
           'run_case', 'run_scalar']

#: Case field → the (node, parameter) pairs it sets ('simulator' or 'controller').
PARAMETERS: dict[str, tuple[tuple[str, str], ...]] = {
    'gain': (('controller', 'gain'),),
    'control_period': (('simulator', 'control_period'), ('controller', 'hold_period')),
    'duration': (('simulator', 'duration'),),
    'dt': (('simulator', 'dt'), ('controller', 'hold_step')),
    'inertia': (('simulator', 'inertia'),),
    'model_inertia': (('controller', 'inertia'),),
    'initial_angular_momentum': (('simulator', 'initial_angular_momentum'),),
    'gyro_noise_std': (('simulator', 'gyro_noise_std'),),
    'gyro_bias': (('simulator', 'gyro_bias'),),
    'mounting_error': (('simulator', 'sensor_to_body'),),
    'latency': (('simulator', 'latency'),),
    'torque_limit': (('controller', 'torque_limit'),),
    'dipole_limit': (('controller', 'dipole_limit'),),
    'actuation': (('simulator', 'actuation'), ('controller', 'actuation')),
    'energy_conserving_hold': (('controller', 'energy_conserving_hold'),),
    'seed': (('simulator', 'seed'),),
    **{name: (('simulator', name),) for name in SPACE_FIELDS},
}
_CONTROLLER_ACTUATION = {'wrench': 'torque', 'magnetorquer': 'magnetorquer'}
_FRAME = 'body'  # body_frame_id and imu_frame_id of both nodes (their defaults)
_PUBLISH = Action.PUBLISH  # looked up once: ~0.2 µs per read from the enum (Python 3.11)


def _mounting_quaternion(rotation_vector: Sequence[float]) -> list[float]:
    """sensor_to_body (x, y, z, w) of a rotation vector (rad); exactly the identity for 0."""
    if not any(rotation_vector):
        return [0.0, 0.0, 0.0, 1.0]
    quaternion: list[float] = Rotation.from_rotvec(np.asarray(rotation_vector, dtype=float)
                                                   ).as_quat().tolist()
    return quaternion


def simulator_overrides(case: Case) -> dict[str, Any]:
    """The ``simulator`` parameters (raw, as in a params file) of ``case``."""
    return {'inertia': list(case.inertia),
            'initial_angular_momentum': list(case.initial_angular_momentum),
            'control_period': case.control_period, 'dt': case.dt, 'duration': case.duration,
            'gyro_noise_std': case.gyro_noise_std, 'gyro_bias': list(case.gyro_bias),
            'sensor_to_body': _mounting_quaternion(case.mounting_error),
            'latency': case.latency, 'actuation': case.actuation, 'seed': case.seed,
            **{name: _raw(getattr(case, name)) for name in SPACE_FIELDS}}


def _raw(value: Any) -> Any:
    """A Case value as a params file holds it (tuples as lists)."""
    return list(value) if isinstance(value, tuple) else value


def controller_overrides(case: Case) -> dict[str, Any]:
    """The ``msm_controller`` parameters (raw, as in a params file) of ``case``."""
    model = case.inertia if case.model_inertia is None else case.model_inertia
    return {'inertia': list(model), 'gain': case.gain,
            'hold_period': case.control_period, 'hold_step': case.dt,
            'torque_limit': case.torque_limit, 'dipole_limit': case.dipole_limit,
            'energy_conserving_hold': case.energy_conserving_hold,
            'actuation': _CONTROLLER_ACTUATION.get(case.actuation, case.actuation)}


def node_values(case: Case) -> tuple[dict[str, Any], dict[str, Any]]:
    """The parsed (simulator, controller) parameters of ``case``, through the nodes' specs.

    Raises:
        ConfigError: a value a node refuses; the message names the node parameter.
    """
    return (parse_parameters(simulator_specs(), simulator_overrides(case)),
            parse_parameters(controller_specs(), controller_overrides(case),
                             check=check_controller))


def run_case(case: Case) -> dict[str, float]:
    """One closed-loop run of ``case`` (module docstring): its :data:`RESULT_FIELDS`."""
    simulator, controller = node_values(case)
    body = SimulatorCore(simulator, lockstep=not simulator['latency'])
    servo = ControllerCore.from_parameters(controller, now=0.0)
    magnetorquer = body.actuation == 'magnetorquer'
    plant = body.plant
    momenta = [plant.momentum]
    peak_torque = 0.0
    peak_dipole = 0.0 if magnetorquer else math.nan
    while True:
        now = body.sim_ns / NS_PER_S
        if magnetorquer:  # the field before imu, as the simulator publishes them
            field = body.measure_field()
            if field is not None:
                servo.on_field(body.sim_ns, _FRAME, field, now=now)
        sample = body.measure()
        if sample is None:  # in the delay line: the latest command stays held
            torque = body.held_torque()
        else:
            reply = servo.on_sample(sample.stamp_ns, _FRAME, sample.omega, now=now)
            if reply.action is not _PUBLISH:
                raise RuntimeError(f'the controller answered {reply.action.value} to the '
                                   f'sample at t = {now} s ({reply.cause}): {case}')
            command = reply.dipole if magnetorquer else reply.torque
            if command is None:
                raise RuntimeError(f'no command for the sample at t = {now} s: {case}')
            taken, reason = body.take_command(_FRAME, command)
            if taken is None:
                raise RuntimeError(f'the simulator refused the command at t = {now} s '
                                   f'({reason}): {case}')
            torque = taken
        if body.done:  # the last sample is answered, the body no longer steps
            break
        body.step(torque)
        momenta.append(plant.momentum)
        norm = math.hypot(*torque)
        if norm > peak_torque:  # max(): a NaN norm leaves the peak as it was
            peak_torque = norm
        if magnetorquer:
            peak_dipole = max(peak_dipole, math.hypot(*body.dipole))
    return _results(case, body, np.array(momenta), peak_torque, peak_dipole)


def _results(case: Case, body: SimulatorCore, momenta: np.ndarray, peak_torque: float,
             peak_dipole: float) -> dict[str, float]:
    summary = body.summary(case.gain)
    law = MetriplecticLaw(body.plant.inertia, case.gain)
    target = law.target
    time_to_aligned: float | None = None
    rate: float | None = None
    if target is not None:
        times = np.arange(len(momenta)) * (body.period_ns / NS_PER_S)
        angles = np.degrees(alignment_angles(momenta, body.plant.inertia, target.index))
        time_to_aligned = settling_time(times, angles, ALIGNED_DEG)
        norm = law.target_momentum_norm(summary.initial_energy)
        rate = None if norm is None else law.decay_rate(norm)
    alignment = math.nan if summary.alignment_deg is None else summary.alignment_deg
    l1, l2, l3 = summary.angular_momentum
    row = {'final_L1': l1, 'final_L2': l2, 'final_L3': l3,
           'final_alignment_deg': alignment,
           'aligned': float(alignment <= ALIGNED_DEG),
           'time_to_aligned': math.nan if time_to_aligned is None else time_to_aligned,
           'relative_energy_drift': summary.relative_energy_drift,
           'peak_torque': peak_torque, 'peak_dipole': peak_dipole,
           'predicted_decay_rate': math.nan if rate is None else rate,
           'steps': float(body.steps)}
    return {name: float(row[name]) for name in RESULT_FIELDS}


def run_scalar(cases: Sequence[Case]) -> list[dict[str, float]]:
    """:func:`run_case` of each case, in order (same fields as the batch engine's)."""
    return [run_case(case) for case in cases]
