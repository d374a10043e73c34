# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The campaign's plots (matplotlib, Agg), only those the SPEC's grid axes allow.

Time to 1° over gain and control period with the linear model's settling time as contours
(:func:`linear_time_to_aligned`), convergence against gyro noise, energy drift, peak torque and
dipole. Which plot needs which axes, and the linear model: docs/campaigns.md (Outputs, The
SPEC).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from msm_ros.campaign.schema import ALIGNED_DEG, Case
from msm_ros.campaign.spec import Campaign, field_value
from msm_ros.law.convergence import alignment_angles, casimir_deficit
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor

__all__ = ['draw_plots', 'initial_angle_deg', 'linear_time_to_aligned']

Rows = list[tuple[Case, Mapping[str, float]]]


def initial_angle_deg(case: Case) -> float:
    """θ₀: the angle (degrees) of L(0) to the axis the gain selects on the true body."""
    inertia = InertiaTensor.from_values(case.inertia)
    target = MetriplecticLaw(inertia, case.gain).target
    if target is None:
        return math.nan
    return float(np.degrees(alignment_angles(np.array(case.initial_angular_momentum),
                                             inertia, target.index)))


def linear_time_to_aligned(case: Case, rate: float) -> float:
    """The settling time (s) the linear model predicts for ``case`` at decay rate r (1/s).

    Near the target axis k the Casimir deficit δ = 1 − |L|²/(2H·I_k)
    (:func:`~msm_ros.law.convergence.casimir_deficit`) is Σ_j a_j θ_j² with
    a_j = |I_k − I_j|/I_j and θ_j the angle components; the Euler part keeps δ on the
    polhode ellipse, whose largest angle is θ_max = √(δ/a_min), and the servo makes δ decay
    as e^(−rt) (:meth:`~msm_ros.law.metriplectic.MetriplecticLaw.decay_rate`). So the
    angle stays below θ₁ = 1° from t_lin = ln(|δ₀| / (a_min θ₁²)) / r (0 when it already
    does; NaN without a target or with r ≤ 0).
    """
    inertia = InertiaTensor.from_values(case.inertia)
    target = MetriplecticLaw(inertia, case.gain).target
    if target is None or not rate > 0.0:
        return math.nan
    moments = inertia.principal_moments
    others = np.delete(moments, target.index)
    a_min = float(np.min(np.abs(moments[target.index] - others) / others))
    deficit = abs(float(casimir_deficit(np.array(case.initial_angular_momentum), inertia,
                                        target.index)))
    ratio = deficit / (a_min * math.radians(ALIGNED_DEG) ** 2)
    return math.log(ratio) / rate if ratio > 1.0 else 0.0


def _median(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.median(finite)) if finite else math.nan


def _label(value: Any) -> str:
    return f'{value:.3g}' if isinstance(value, float) else str(value)


def _cells(rows: Rows, gains: Sequence[Any], periods: Sequence[Any],
           value: Callable[[Rows], float]) -> np.ndarray:
    grid = np.full((len(periods), len(gains)), math.nan)
    for j, period in enumerate(periods):
        for i, gain in enumerate(gains):
            cell = [(c, r) for c, r in rows if c.gain == gain and c.control_period == period]
            if cell:
                grid[j, i] = value(cell)
    return grid


def _heat(ax: Any, grid: np.ndarray, gains: Sequence[Any], periods: Sequence[Any],
          label: str, *, log: bool = False) -> None:
    import matplotlib.colors as colors
    data = np.ma.masked_invalid(grid)
    norm = None
    if log and data.count() and float(data.min()) > 0.0:
        norm = colors.LogNorm(vmin=float(data.min()), vmax=float(data.max()))
    cmap = colors.ListedColormap(['white']) if not data.count() else None
    image = ax.imshow(data, origin='lower', aspect='auto', norm=norm, cmap=cmap)
    ax.set_facecolor('0.8')
    ax.figure.colorbar(image, ax=ax, label=label)
    ax.set_xticks(range(len(gains)), [_label(g) for g in gains])
    ax.set_yticks(range(len(periods)), [_label(p) for p in periods])
    ax.set(xlabel="gain 2kC' [s]", ylabel='control period [s]')


def _time_map(rows: Rows, campaign: Campaign, folder: Path, plt: Any) -> Path:
    gains, periods = campaign.axes['gain'], campaign.axes['control_period']
    if 'gyro_noise_std' in campaign.axes:
        lowest = min(campaign.axes['gyro_noise_std'])
        rows = [(c, r) for c, r in rows if c.gyro_noise_std == lowest]
    measured = _cells(rows, gains, periods, lambda cell: _median(
        [r['time_to_aligned'] for _, r in cell if r['aligned'] == 1.0]))
    predicted = _cells(rows, gains, periods, lambda cell: _median(
        [linear_time_to_aligned(c, r['predicted_decay_rate']) for c, r in cell]))
    fig, ax = plt.subplots(figsize=(7, 5))
    _heat(ax, measured, gains, periods, f'median time to {ALIGNED_DEG:g}° [s]')
    finite = predicted[np.isfinite(predicted)]
    if len(gains) > 1 and len(periods) > 1 and finite.size and np.ptp(finite) > 0:
        x, y = np.meshgrid(range(len(gains)), range(len(periods)))
        lines = ax.contour(x, y, np.ma.masked_invalid(predicted), colors='k',
                           linewidths=0.8)
        ax.clabel(lines, fmt='%.0f s', fontsize=8)
    for j in range(len(periods)):
        for i in range(len(gains)):
            if math.isfinite(measured[j, i]):
                ax.text(i, j, f'{measured[j, i]:.0f}', ha='center', va='center', fontsize=7)
    ax.set_title(f'median time to {ALIGNED_DEG:g}°; contours: the linear model\'s settling '
                 'time')
    return _save(fig, folder / 'time_to_aligned.png', plt)


def _noise_plot(rows: Rows, campaign: Campaign, folder: Path, plt: Any) -> Path:
    noises = campaign.axes['gyro_noise_std']
    groups = campaign.axes.get('gain', [None])
    fig, ax = plt.subplots(figsize=(6, 4))
    for gain in groups:
        chosen = [(c, r) for c, r in rows if gain is None or c.gain == gain]
        fractions = [np.mean([r['aligned'] for c, r in chosen if c.gyro_noise_std == noise])
                     for noise in noises]
        ax.plot(range(len(noises)), fractions, marker='o',
                label='all runs' if gain is None else f"2kC' = {gain:.3g} s")
    ax.set_xticks(range(len(noises)), [_label(n) for n in noises])
    ax.set(xlabel='gyro noise std [rad/s]', ylabel=f'P(aligned within {ALIGNED_DEG:g}°)',
           ylim=(-0.05, 1.05), title='probability of convergence against gyro noise')
    ax.legend(fontsize=8)
    return _save(fig, folder / 'convergence_vs_noise.png', plt)


def _map_or_line(rows: Rows, campaign: Campaign, folder: Path, plt: Any, name: str,
                 value: Callable[[Rows], float], label: str, *, log: bool) -> Path | None:
    axes = campaign.axes
    fig, ax = plt.subplots(figsize=(7, 5) if {'gain', 'control_period'} <= set(axes)
                           else (6, 4))
    if {'gain', 'control_period'} <= set(axes):
        grid = _cells(rows, axes['gain'], axes['control_period'], value)
        _heat(ax, grid, axes['gain'], axes['control_period'], label, log=log)
    else:
        keys = [k for k in ('gain', 'control_period') if k in axes] + list(axes)
        if not keys:
            plt.close(fig)
            return None
        key = keys[0]
        values = axes[key]
        ys = [value([(c, r) for c, r in rows if field_value(c, key) == v]) for v in values]
        ax.plot(range(len(values)), ys, marker='o')
        ax.set_xticks(range(len(values)), [_label(v) for v in values])
        ax.set(xlabel=key, ylabel=label, yscale='log' if log and all(
            y > 0 for y in ys if math.isfinite(y)) else 'linear')
    ax.set_title(label)
    return _save(fig, folder / name, plt)


def _largest(field: str) -> Callable[[Rows], float]:
    def largest(cell: Rows) -> float:
        return max(r[field] for _, r in cell)
    return largest


def _save(fig: Any, path: Path, plt: Any) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_plots(campaign: Campaign, results: Sequence[Mapping[str, float]], folder: Path
               ) -> list[Path]:
    """The plots the axes of ``campaign`` allow (module docstring), in ``folder``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    rows: Rows = list(zip(campaign.cases, results, strict=True))
    axes = campaign.axes
    drawn: list[Path | None] = []
    if {'gain', 'control_period'} <= set(axes):
        drawn.append(_time_map(rows, campaign, folder, plt))
    if 'gyro_noise_std' in axes:
        drawn.append(_noise_plot(rows, campaign, folder, plt))
    if {'gain', 'control_period'} & set(axes):
        drawn.append(_map_or_line(
            rows, campaign, folder, plt, 'energy_drift.png',
            lambda cell: _median([abs(r['relative_energy_drift']) for _, r in cell]),
            'median |H drift| (relative)', log=True))
    for kind, field, name in (('wrench', 'peak_torque', 'peak_torque.png'),
                              ('magnetorquer', 'peak_dipole', 'peak_dipole.png')):
        chosen = [(c, r) for c, r in rows if c.actuation == kind]
        if chosen and axes:
            unit = 'N·m' if kind == 'wrench' else 'A·m²'
            drawn.append(_map_or_line(
                chosen, campaign, folder, plt, name, _largest(field),
                f'largest {field.replace("_", " ")} [{unit}] ({kind} runs)', log=False))
    return [path for path in drawn if path is not None]
