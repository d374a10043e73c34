# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Content of the controller's ``/diagnostics`` status (pure; the node wraps it in messages).

:class:`InputWindow` accumulates per-sample figures between two reports with a few float
operations; :func:`assess` turns one window plus the latest state into a level, a reason
and key/value pairs: input rate, latency (receive time − stamp), rejected counts by cause,
saturation ratio, and the physics of the latest sample in the body frame: H (eq.
H.rigidbody.L), the Casimir |L|², the angle of L to the target axis (named as in the paper,
e.g. ``alignment to L(1) [deg]`` for a positive gain) and the servo power τ·ω (zero for the
ideal MSM, eq. tau.servo.L).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from msm_ros.controller.input_guard import Rejection
from msm_ros.law.casimir import Casimir
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.servo.core import Level, WatchdogState
from msm_ros.typing import Array

__all__ = ['InputWindow', 'ControllerState', 'assess', 'LATENCY_BOUND']

#: Largest |receive time − stamp|, s, still taken for a latency: beyond it the stamps come
#: from another clock than the node's (sim-time stamps on a wall-clock node, a device clock).
LATENCY_BOUND = 10.0


@dataclass
class InputWindow:
    """Figures of the samples accepted since the last report.

    A latency (s) of NaN is a sample without a receive time.
    """

    samples: int = 0
    saturated: int = 0
    latency_samples: int = 0
    latency_sum: float = 0.0
    latency_max: float = -math.inf
    latency_min: float = math.inf

    def add(self, latency: float, saturated: bool) -> None:
        """Count one accepted sample: its latency (s; NaN: unknown) and whether τ saturated."""
        self.samples += 1
        self.saturated += saturated
        if latency == latency:  # not NaN
            self.latency_samples += 1
            self.latency_sum += latency
            if latency > self.latency_max:
                self.latency_max = latency
            if latency < self.latency_min:
                self.latency_min = latency


def _latency(window: InputWindow) -> list[tuple[str, str]]:
    """Mean and max latency, or 'n/a' and why: no sample, or stamps of another clock."""
    if not window.latency_samples:
        why = 'n/a' if not window.samples else 'n/a (no receive times)'
        return [('latency mean [s]', why), ('latency max [s]', why)]
    if max(window.latency_max, -window.latency_min) > LATENCY_BOUND:
        offset = window.latency_sum / window.latency_samples
        why = (f'n/a (stamps are {offset:.4g} s off the node clock: another clock, e.g. '
               'sim-time stamps on a node without use_sim_time)')
        return [('latency mean [s]', why), ('latency max [s]', why)]
    return [('latency mean [s]', f'{window.latency_sum / window.latency_samples:.6g}'),
            ('latency max [s]', f'{window.latency_max:.6g}')]


@dataclass
class ControllerState:
    """Everything one report needs; vectors in the body frame, SI units."""

    window: InputWindow
    window_seconds: float
    watchdog: WatchdogState
    silence: float | None
    imu_timeout: float
    rejected: Mapping[Rejection, int]
    rejected_in_window: int
    qos_incompatible: int
    inertia: InertiaTensor
    gain: float
    omega: Array | None
    torque: Array | None
    bias: Array = field(default_factory=lambda: np.zeros(3))
    estimating_bias: bool = False
    saturation_warn_ratio: float = 0.5
    casimir: Casimir | None = None  # a non-constant form: no target axis, its 2kC' reported


def _physics(state: ControllerState) -> list[tuple[str, str]]:
    if state.omega is None:
        return []
    momentum = state.inertia.angular_momentum(state.omega)
    values = [('H [J]', f'{float(state.inertia.hamiltonian(momentum)):.9g}'),
              ('|L|^2 [N^2 m^2 s^2]', f'{float(momentum @ momentum):.9g}')]
    law = MetriplecticLaw(state.inertia, state.gain, casimir=state.casimir)
    target = law.target
    if law.casimir is not None:
        values.append(("2kC'(L^2) [s]", f'{float(law.gain_at(momentum)):.6g}'))
    if target is not None:
        angle = math.degrees(float(state.inertia.axis_angles(momentum)[target.index]))
        values.append((f'alignment to {target.name} [deg]', f'{angle:.6g}'))
    if state.torque is not None:
        values.append(('servo power tau.omega [W]', f'{float(state.torque @ state.omega):.6g}'))
    return values


def assess(state: ControllerState) -> tuple[Level, str, list[tuple[str, str]]]:
    """Level, reason and key/value pairs of one report (worst condition decides)."""
    window = state.window
    ratio = window.saturated / window.samples if window.samples else 0.0
    problems: list[tuple[Level, str]] = []
    if state.watchdog is WatchdogState.WAITING:
        problems.append((Level.WARN, 'waiting for imu'))
    elif state.watchdog is WatchdogState.TIMED_OUT:
        problems.append((Level.ERROR, (f'no imu for {state.silence:.3f} s '
                                       f'(> imu_timeout {state.imu_timeout} s): torque zeroed')))
    if state.qos_incompatible:
        problems.append((Level.ERROR, (f'{state.qos_incompatible} incompatible QoS events '
                                       '(messages silently dropped)')))
    if state.rejected_in_window:
        causes = ', '.join(f'{cause.value} {count}' for cause, count in state.rejected.items()
                           if count)
        problems.append((Level.WARN, (f'{state.rejected_in_window} samples rejected '
                                      f'(total: {causes})')))
    if ratio > state.saturation_warn_ratio:
        problems.append((Level.WARN, f'torque saturated in {100 * ratio:.0f}% of samples'))
    if state.estimating_bias:
        problems.append((Level.WARN, 'estimating gyro bias (body must be at rest)'))
    level = max((lvl for lvl, _ in problems), default=Level.OK)
    message = '; '.join(text for _, text in problems) or 'ok'
    values = [
        ('state', state.watchdog.value),
        ('input rate [Hz]', f'{window.samples / state.window_seconds:.6g}'),
        *_latency(window),
        ('saturation ratio', f'{ratio:.6g}'),
        ('silence [s]', 'n/a' if state.silence is None else f'{state.silence:.6g}'),
        ('qos incompatible events', str(state.qos_incompatible)),
        ('gyro bias (sensor frame) [rad/s]', ' '.join(f'{b:.6g}' for b in state.bias)),
    ]
    values += [(f'rejected {cause.value}', str(state.rejected.get(cause, 0)))
               for cause in Rejection]
    return level, message, values + _physics(state)
