# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The body and its arrows from a recording: an animation (GIF or MP4) and one still (PNG).

The same scene as the live ``markers`` (:class:`msm_ros.view.scene.Scene`: the body's shape,
L, ω = σ⁻¹L and τ in the inertial frame ``world``, the target axis) drawn with matplotlib's 3-D
axes from the recorded attitude (imu orientation), L = σω and the torque. GIF by PillowWriter,
MP4 when ffmpeg exists; few frames at low resolution by default (it costs, docs/visualization.md).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, cast

import matplotlib

matplotlib.use('Agg')  # before pyplot is imported
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FFMpegWriter, PillowWriter, writers

from msm_ros.physics.rigid_body import InertiaTensor, PrincipalAxis
from msm_ros.typing import Array
from msm_ros.view.scene import ARROWS, BODY_SIZE, Frame, Scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D

__all__ = ['Recording', 'animate', 'render_still', 'animation_suffix', 'FRAMES', 'PIXELS', 'FPS']

#: Default frames, square size in pixels and frames per second of the animation.
FRAMES, PIXELS, FPS = 60, 320, 15
_DPI = 80
_BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8)
              if bin(a ^ b).count('1') == 1]  # cube corners differing in one coordinate


class Recording:
    """What the scene needs per sample: time (s), attitude (N, 4), L and τ (N, 3), σ, target."""

    def __init__(self, time: Array, quaternion: Array, momentum: Array, torque: Array,
                 inertia: InertiaTensor, target: PrincipalAxis | None) -> None:
        self.time, self.quaternion, self.momentum = time, quaternion, momentum
        self.torque = np.nan_to_num(torque)  # no wrench for a sample: drawn as none
        self.scene = Scene(inertia, momentum[0], target)

    def frame(self, index: int) -> Frame:
        """The scene of sample ``index``."""
        return self.scene.frame(self.quaternion[index], self.momentum[index],
                                self.torque[index])


def _body_outline(scene: Scene) -> Array:
    """The body's outline in its principal axes as one polyline, (K, 3), NaN rows between parts.

    A box: its 12 edges; an ellipsoid: its 3 principal ellipses.
    """
    half = scene.shape.size / 2.0
    gap = np.full((1, 3), np.nan)
    if scene.shape.kind == 'box':
        corners = np.array([[(c >> k & 1) * 2 - 1 for k in range(3)] for c in range(8)]) * half
        parts = [corners[[a, b]] for a, b in _BOX_EDGES]
    else:
        angle = np.linspace(0.0, 2.0 * np.pi, 37)
        parts = []
        for i, j in ((0, 1), (1, 2), (0, 2)):
            ring = np.zeros((angle.size, 3))
            ring[:, i], ring[:, j] = half[i] * np.cos(angle), half[j] * np.sin(angle)
            parts.append(ring)
    return np.vstack([np.vstack([part, gap]) for part in parts])


class _Artist:
    """The 3-D axes of one figure and the lines each frame moves."""

    def __init__(self, recording: Recording, pixels: int) -> None:
        self.recording = recording
        self.figure: Figure = plt.figure(figsize=(pixels / _DPI, pixels / _DPI), dpi=_DPI)
        ax = cast('Axes3D', self.figure.add_subplot(projection='3d'))
        limit = 1.1 * BODY_SIZE
        ax.set(xlim=(-limit, limit), ylim=(-limit, limit), zlim=(-limit, limit),
               xlabel='x', ylabel='y', zlabel='z')
        ax.set_box_aspect((1, 1, 1))
        ticks = [-BODY_SIZE, 0.0, BODY_SIZE]  # few: the 3-D axes' text is most of a frame
        ax.set(xticks=ticks, yticks=ticks, zticks=ticks, xticklabels=[], yticklabels=[],
               zticklabels=[])
        self.figure.subplots_adjust(left=0.0, right=0.95, bottom=0.06, top=0.94)
        self._outline = _body_outline(recording.scene)
        self._body = ax.plot([], [], [], color='dimgray', linewidth=0.8)[0]
        self._arrows = [ax.plot([], [], [], color=rgba, linewidth=2.5, label=name)[0]
                        for name, rgba in ARROWS]
        self._axis = ax.plot([], [], [], color='goldenrod', linestyle='--', linewidth=1.0,
                             label='target')[0]
        ax.legend(loc='upper left', fontsize=6)
        self._title = ax.set_title('', fontsize=7)
        self.ax = ax

    def draw(self, index: int) -> None:
        """Move the lines to sample ``index``."""
        frame = self.recording.frame(index)
        rotation = _rotation(frame.shape_quaternion)
        self._body.set_data_3d(*(self._outline @ rotation.T).T)
        for line, end in zip(self._arrows, frame.arrows, strict=True):
            line.set_data_3d(*np.stack([np.zeros(3), end]).T)
        if frame.axis is not None:
            self._axis.set_data_3d(*np.stack([-frame.axis, frame.axis]).T)
        self._title.set_text(f'frame world, t = {self.recording.time[index]:.1f} s')


def _rotation(quaternion: Array) -> Array:
    from scipy.spatial.transform import Rotation
    return cast('Array', Rotation.from_quat(quaternion).as_matrix())


def animation_suffix() -> str:
    """``.mp4`` when matplotlib finds ffmpeg, else ``.gif``."""
    return '.mp4' if writers.is_available('ffmpeg') else '.gif'


def animate(recording: Recording, path: Path, *, frames: int = FRAMES, pixels: int = PIXELS,
            fps: int = FPS, progress: Callable[[int, int], None] | None = None) -> Path:
    """Write ``frames`` evenly spaced samples of ``recording`` to ``path`` (.gif or .mp4)."""
    indices = np.unique(np.linspace(0, len(recording.time) - 1, frames).round().astype(int))
    artist = _Artist(recording, pixels)
    writer = FFMpegWriter(fps=fps) if path.suffix == '.mp4' else PillowWriter(fps=fps)
    with writer.saving(artist.figure, str(path), _DPI):
        for k, index in enumerate(indices.tolist()):
            artist.draw(index)
            writer.grab_frame()  # one draw per frame (FuncAnimation draws twice)
            if progress is not None:
                progress(k + 1, len(indices))
    plt.close(artist.figure)
    return path


def render_still(recording: Recording, path: Path, index: int | None = None, *,
                 pixels: int = PIXELS) -> Path:
    """One scene as a PNG: sample ``index``, by default the one of the largest |τ|."""
    if index is None:  # the servo at its work (the first sample with no torque recorded)
        index = int(np.argmax(np.linalg.norm(recording.torque, axis=1)))
    artist = _Artist(recording, pixels)
    artist.draw(index % len(recording.time))
    artist.figure.savefig(path, dpi=_DPI)
    plt.close(artist.figure)
    return path
