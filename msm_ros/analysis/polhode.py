# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The polhodes of a run: L/|L| on the momentum sphere across the energy levels (PNG).

The way rigid-body texts draw the Euler top: on the sphere |L| = const, the curves of constant
H are its intersections with the energy ellipsoids (the polhodes, eq. MPdotL without torque).
The MSM keeps H and changes |L| (eq. tau.servo.L), so the run is drawn as L/|L| on the unit
sphere, where the polhodes are the levels of 2H/|L|² = Σ l_i²/I_i: torque-free motion stays on
one, the servo crosses them to its target axis. Derivation: docs/visualization.md (Polhodes).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, cast

import contourpy
import matplotlib

matplotlib.use('Agg')  # before pyplot is imported
import matplotlib.pyplot as plt
import numpy as np

from msm_ros.analysis.metrics import TimeSeries
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d.axes3d import Axes3D

__all__ = ['polhodes', 'plot_polhodes', 'POLHODE_LEVELS']

#: Polhodes drawn on each side of the separatrix.
POLHODE_LEVELS = 6
_GRID = (121, 241)  # θ × φ samples of the sphere


def polhodes(inertia: InertiaTensor, levels: Array) -> list[list[Array]]:
    """Per level of 2H/|L|² (1/(kg·m²)), its curves on the unit sphere, (n, 3) in the body frame.

    Level sets of Σ u_i²/I_i over a θ × φ grid of the sphere in principal axes (contourpy),
    turned into the body frame by σ's principal axes.
    """
    theta, phi = np.meshgrid(np.linspace(0.0, np.pi, _GRID[0]),
                             np.linspace(0.0, 2.0 * np.pi, _GRID[1]), indexing='ij')
    unit = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                     np.cos(theta)], axis=-1)
    value = unit ** 2 @ (1.0 / np.asarray(inertia.principal_moments, dtype=float))
    generator = contourpy.contour_generator(phi, theta, value)
    axes = np.asarray(inertia.principal_axes, dtype=float)
    curves = []
    for level in levels:
        lines = cast('list[Array]', generator.lines(float(level)))
        curves.append([np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)],
                                axis=-1) @ axes.T for p, t in (line.T for line in lines)])
    return curves


def _levels(inertia: InertiaTensor) -> tuple[Array, float]:
    """Levels of 2H/|L|² between 1/I_max and 1/I_min, evenly on each side of the separatrix."""
    low, mid, high = (1.0 / float(m) for m in inertia.principal_moments[::-1])
    side = np.linspace(0.0, 1.0, POLHODE_LEVELS + 2)[1:-1]
    return np.concatenate([low + side * (mid - low), mid + side * (high - mid)]), mid


def plot_polhodes(series: TimeSeries, path: Path, title: str = '') -> Path:
    """Plot L(t)/|L(t)| on the momentum sphere with the polhodes of σ into ``path``."""
    inertia = series.inertia
    fig = plt.figure(figsize=(6, 6))
    ax = cast('Axes3D', fig.add_subplot(projection='3d'))
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    ax.plot_surface(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color='lightgray',
                    alpha=0.15, linewidth=0)
    levels, separatrix = _levels(inertia)
    for k, curves in enumerate(polhodes(inertia, np.append(levels, separatrix))):
        last = k == len(levels)
        for curve in curves:
            ax.plot(*curve.T, color='tab:red' if last else 'tab:blue',
                    linewidth=1.0 if last else 0.5, linestyle='--' if last else '-')
    ax.plot([], [], color='tab:blue', linewidth=0.5, label='polhodes (2H/|L|² constant)')
    ax.plot([], [], color='tab:red', linestyle='--', label='separatrix (2H/|L|² = 1/I_mid)')
    momentum = series.angular_momentum
    norm = np.linalg.norm(momentum, axis=1, keepdims=True)
    direction = momentum / np.where(norm > 0.0, norm, 1.0)
    stride = max(1, len(direction) // 20_000)
    curve = np.vstack([direction[::stride], direction[-1:]])
    ax.plot(*curve.T, color='black', linewidth=1.0, label='L(t)/|L(t)|')
    ax.scatter(*direction[0], color='green', s=30, label='start')
    ax.scatter(*direction[-1], color='red', s=30, label='end')
    for axis in inertia.paper_axes:
        end = 1.15 * np.asarray(inertia.principal_axes, dtype=float)[:, axis.index]
        ax.plot(*np.stack([-end, end]).T, color='gray', linewidth=0.6)
        ax.text(*end, axis.name, fontsize='small')
    ax.set(xlabel='$l_x$', ylabel='$l_y$', zlabel='$l_z$',
           title=title or 'Polhodes: L/|L| on the momentum sphere (body frame)')
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=20.0, azim=20.0)  # L(1), the paper's target, faces the reader
    ax.legend(loc='upper left', fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
