# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""PNG plots of a recording in the style of the paper's figures (matplotlib, Agg backend).

L against time (Figs 1, 3, 5, …), the phase portrait on the energy ellipsoid and the momentum
sphere (Figs 2, 4, 6, …), the invariants, the power and the actuation runs' figures (motors,
reaction wheels, magnetorquer, B-dot); principal axes carry the paper's names L(1), L(2),
L(3). The list: docs/recording-analysis.md (Inside the analysis).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import matplotlib

matplotlib.use('Agg')  # before pyplot is imported
import matplotlib.pyplot as plt
import numpy as np

from msm_ros.analysis.metrics import TimeSeries, utilisation
from msm_ros.bag.cdr import JointSeries, VectorSeries
from msm_ros.physics.rigid_body import PrincipalAxis

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D

__all__ = ['plot_all', 'plot_momentum', 'plot_phase_portrait', 'plot_invariants',
           'plot_power', 'plot_magnetorquer', 'plot_motors', 'plot_wheels',
           'plot_bdot_comparison', 'envelope']

#: Time bins of a long line plot: a 7-inch figure at 120 dpi is ≈ 800 px wide.
BINS = 2000
#: Most points of the 3-D L(t) curve (a smooth curve: a stride loses nothing visible).
CURVE_POINTS = 20_000


def envelope(time: np.ndarray, values: np.ndarray, bins: int = BINS
             ) -> tuple[np.ndarray, np.ndarray]:
    """What a line plot of a long series can show, in ≈ 2·bins points.

    The first and last sample and each bin's minimum and maximum, in time order. matplotlib would
    otherwise draw every sample (≈ 6 s for 10⁶ samples and four figures). Short series unchanged.
    """
    n = time.size
    width = n // bins
    if width < 2:
        return time, values
    blocks = values[:width * bins].reshape(bins, width)
    start = np.arange(bins)[:, None] * width
    pair = np.sort(np.stack([blocks.argmin(axis=1), blocks.argmax(axis=1)], axis=1), axis=1)
    index = np.concatenate([[0], (pair + start).ravel(), np.arange(width * bins, n), [n - 1]])
    index = index[np.concatenate([[True], np.diff(index) > 0])]  # each sample once
    return time[index], values[index]


def _line(ax: Axes, time: np.ndarray, values: np.ndarray, **style: Any) -> None:
    ax.plot(*envelope(time, values), **style)


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_momentum(series: TimeSeries, path: Path, title: str = '') -> Path:
    """Plot the body-frame angular momentum L(t) into ``path``."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, name in enumerate('xyz'):
        _line(ax, series.time, series.angular_momentum[:, k], label=f'$L_{name}$')
    ax.set(xlabel='t [s]', ylabel='L [N·m·s] (body frame)', title=title or 'Angular momentum')
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _surface(ax: Axes3D, axes_matrix: np.ndarray, radii: np.ndarray, color: str,
             label: str) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    unit = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    points = (unit * radii) @ axes_matrix.T
    ax.plot_wireframe(points[..., 0], points[..., 1], points[..., 2], color=color,
                      linewidth=0.3, alpha=0.4, label=label)


def plot_phase_portrait(series: TimeSeries, path: Path, title: str = '') -> Path:
    """Plot L(t) on the energy ellipsoid and the momentum sphere into ``path``."""
    inertia = series.inertia
    fig = plt.figure(figsize=(6, 6))
    ax = cast('Axes3D', fig.add_subplot(projection='3d'))
    energy = float(series.energy[0])
    _surface(ax, inertia.principal_axes, np.sqrt(2.0 * energy * inertia.principal_moments),
             'tab:orange', f'energy ellipsoid H = {energy:.4g} J')
    radius = float(np.sqrt(series.momentum_norm_sq[-1]))
    _surface(ax, np.eye(3), np.full(3, radius), 'tab:blue', f'momentum sphere |L| = {radius:.4g}')
    momentum = series.angular_momentum
    curve = momentum[::-(-len(momentum) // CURVE_POINTS)] if len(momentum) else momentum
    curve = np.vstack([curve, momentum[-1:]])
    ax.plot(curve[:, 0], curve[:, 1], curve[:, 2], color='black', linewidth=0.8, label='L(t)')
    ax.scatter(*momentum[0], color='green', s=30, label='start')
    ax.scatter(*momentum[-1], color='red', s=30, label='end')
    for axis, style in zip(inertia.paper_axes, ('-', '--', ':'), strict=True):
        end = radius * inertia.principal_axes[:, axis.index]
        ax.plot(*np.stack([-end, end]).T, color='gray', linestyle=style, linewidth=0.8,
                label=axis.label)
    ax.set(xlabel='$L_x$', ylabel='$L_y$', zlabel='$L_z$', title=title or 'Phase portrait')
    ax.set_box_aspect((1, 1, 1))
    ax.legend(loc='upper left', fontsize='small')
    return _save(fig, path)


def plot_invariants(series: TimeSeries, path: Path, target: PrincipalAxis | None = None) -> Path:
    """(H − H₀)/H₀ and |L|², with the aligned level 2H₀·I of the ``target`` axis if given."""
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    _line(top, series.time, series.relative_energy_drift)
    top.set(ylabel='(H − H₀)/H₀', title='Energy (conserved by the MSM) and |L|² (its Casimir)')
    _line(bottom, series.time, series.momentum_norm_sq, label='|L|²')
    if target is not None:
        bottom.axhline(2.0 * float(series.energy[0]) * target.moment, color='gray',
                       linestyle='--', label=f'2H·I, target {target.label}')
    bottom.set(xlabel='t [s]', ylabel='|L|² [N²·m²·s²]')
    bottom.legend()
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_free_energy(series: TimeSeries, path: Path) -> Path:
    """Plot the Casimir G = 2kC(L²(t)) and the free energy F = H + ζ_G·G.

    (eq. free.energy.F.rigidbody; monotonically decreasing under the MSM).
    """
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    _line(top, series.time, series.casimir)
    top.set(ylabel='2kC(L²) [s·N²·m²·s²]', title='Casimir C(L²(t)) (the entropy) and the '
            'free energy F = H + ζC')
    _line(bottom, series.time, series.free_energy)
    bottom.set(xlabel='t [s]', ylabel='F [J]')
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_power(series: TimeSeries, path: Path) -> Path:
    """Plot the servo power τ·ω (zero for eq. tau.servo.L) into ``path``."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    _line(ax, series.time, series.power)
    ax.set(xlabel='t [s]', ylabel='τ·ω [W]', title='Servo power (zero for eq. tau.servo.L)')
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_magnetorquer(start_stamp: float, dipole: VectorSeries, field: VectorSeries,
                      path: Path) -> Path:
    """Plot the magnetorquer's dipole m and the measured field B.

    The magnetorquer's dipole m (A·m², body frame) and the measured field B (µT, sensor frame)
    against time since the first IMU sample (``start_stamp``, s).
    """
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for ax, series, scale, unit in ((top, dipole, 1.0, 'm [A·m²] (body frame)'),
                                    (bottom, field, 1e6, 'B [µT] (sensor frame)')):
        time = series.stamp_ns / 1e9 - start_stamp
        for k, name in enumerate('xyz'):
            _line(ax, time, series.vector[:, k] * scale, label=name)
        ax.set(ylabel=unit)
        ax.legend(fontsize='small')
        ax.grid(alpha=0.3)
    top.set(title='Magnetorquer: dipole m (τ = m × B) and measured field')
    bottom.set(xlabel='t [s]')
    return _save(fig, path)


def plot_motors(start_stamp: float, commands: JointSeries, path: Path,
                limits: Sequence[float] | None = None) -> Path:
    """Plot the allocator's commands per joint and their utilisation.

    The allocator's commands per joint against time since the first IMU sample, and with the
    actuator limits known the utilisation max_i |u_i|/ℓ_i (1 = saturated).
    """
    rows = 1 if limits is None else 2
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(7, 2.5 + 2.5 * rows),
                             squeeze=False)
    time = commands.stamp_ns / 1e9 - start_stamp
    top = axes[0, 0]
    for k, name in enumerate(commands.names):
        _line(top, time, commands.effort[:, k], label=name)
    top.set(ylabel='command (units of actuator_axes)', title='Actuator commands '
            '(joint_commands effort)')
    top.legend(fontsize='small')
    if limits is not None:
        bottom = axes[1, 0]
        _line(bottom, time, utilisation(commands, limits))
        bottom.axhline(1.0, color='gray', linestyle='--', label='saturated (common factor)')
        bottom.set(ylabel='max |u_i|/ℓ_i', ylim=(0.0, 1.1))
        bottom.legend(fontsize='small')
    axes[-1, 0].set(xlabel='t [s]')
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_wheels(start_stamp: float, states: JointSeries, path: Path) -> Path:
    """Plot the reaction wheels' ``joint_states`` against time since the first IMU sample.

    Speeds Ω (rad/s), applied motor torques u (N·m) and mechanical powers uΩ (W).
    """
    speeds = states.velocity
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 9))
    time = states.stamp_ns / 1e9 - start_stamp
    rows = ((speeds, 'Ω [rad/s]', 'Wheel speeds (joint_states velocity)'),
            (states.effort, 'u [N m]', 'Applied motor torques (joint_states effort)'),
            (speeds * states.effort, 'u Ω [W]', 'Motor power per wheel'))
    for ax, (values, label, title) in zip(axes, rows, strict=True):
        for k, name in enumerate(states.names):
            _line(ax, time, values[:, k], label=name)
        ax.set(ylabel=label, title=title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize='small')
    axes[-1].set(xlabel='t [s]')
    return _save(fig, path)


def plot_bdot_comparison(series: TimeSeries, time: np.ndarray, drift: np.ndarray,
                         path: Path) -> Path:
    """Plot (H − H₀)/H₀ of the recorded MSM run and of a B-dot run.

    The B-dot run (``time`` s, ``drift``) starts from the same state: B-dot detumbles
    (dissipates H), the MSM keeps H and reorients.
    """
    fig, ax = plt.subplots(figsize=(7, 3.5))
    _line(ax, series.time, series.relative_energy_drift, label='MSM through magnetorquers')
    _line(ax, time, drift, label='B-dot, m = −k dB/dt')
    ax.set(xlabel='t [s]', ylabel='(H − H₀)/H₀',
           title='Energy: B-dot dissipates it, the MSM keeps it')
    ax.legend(fontsize='small')
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_all(series: TimeSeries, folder: Path,
             target: PrincipalAxis | None = None) -> list[Path]:
    """Write the five plots into ``folder``; returns their paths."""
    return [plot_momentum(series, folder / 'momentum.png'),
            plot_phase_portrait(series, folder / 'phase_portrait.png'),
            plot_invariants(series, folder / 'invariants.png', target),
            plot_free_energy(series, folder / 'free_energy.png'),
            plot_power(series, folder / 'power.png')]
