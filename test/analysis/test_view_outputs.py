# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_analyze's pictures of the motion: the polhodes, the animation and its still."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from msm_ros.analysis.animation import Recording, animate, animation_suffix, render_still
from msm_ros.analysis.polhode import polhodes
from msm_ros.apps.analyze import main
from msm_ros.physics.rigid_body import InertiaTensor
from support.bags import MOMENTS, trajectory, write_recording

INERTIA = InertiaTensor.from_values(MOMENTS.tolist())


@pytest.mark.parametrize('values', [MOMENTS.tolist(), [2.0, 0.1, 0.3, 0.1, 3.0, -0.2, 0.3,
                                                        -0.2, 2.5]])
def test_polhodes_are_unit_curves_of_constant_two_h_over_l_squared(values):
    inertia = InertiaTensor.from_values(values)
    inverse = 1.0 / inertia.principal_moments
    levels = [inverse[0] + f * (inverse[2] - inverse[0]) for f in (0.1, 0.5, 0.9)]
    for level, curves in zip(levels, polhodes(inertia, np.array(levels)), strict=True):
        points = np.vstack(curves)
        assert len(points) > 100
        np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0, atol=1e-12)
        two_h = np.einsum('ij,jk,ik->i', points, inertia.inverse, points)  # u·σ⁻¹u
        np.testing.assert_allclose(two_h, level, rtol=2e-3)


def _recording(samples: int) -> Recording:
    t, momentum = trajectory([1.0, 0.1, 0.1], 0.1, 0.1 * (samples - 1))
    angle = 0.05 * np.arange(samples)
    quaternion = np.stack([np.sin(angle / 2), np.zeros(samples), np.zeros(samples),
                           np.cos(angle / 2)], axis=1)
    return Recording(t, quaternion, momentum, np.full_like(momentum, np.nan), INERTIA,
                     INERTIA.paper_axes[0])


def test_animation_has_the_frames_and_size_asked(tmp_path):
    seen = []
    path = animate(_recording(50), tmp_path / 'a.gif', frames=12, pixels=160,
                   progress=lambda done, total: seen.append((done, total)))
    with Image.open(path) as movie:
        assert (movie.n_frames, movie.size) == (12, (160, 160))
    assert seen == [(k, 12) for k in range(1, 13)]
    with Image.open(render_still(_recording(5), tmp_path / 's.png', pixels=200)) as still:
        assert still.size == (200, 200)


def test_msm_analyze_draws_polhodes_and_animates_unless_told_not(tmp_path):
    t, momentum = trajectory([1.0, 0.1, 0.1], 0.1, 30.0)
    bag = write_recording(tmp_path / 'run.mcap', t, momentum, 0.1)
    args = [str(bag), '--inertia', *map(str, MOMENTS), '--gain', '0.1', '--no-csv']
    assert main([*args, '-o', str(tmp_path / 'full'), '--animation-frames', '8']) == 0
    movie = tmp_path / 'full' / f'animation{animation_suffix()}'  # .mp4 where ffmpeg is
    if movie.suffix == '.gif':
        with Image.open(movie) as gif:
            assert gif.n_frames == 8
    for path in (movie, tmp_path / 'full' / 'polhodes.png', tmp_path / 'full' / 'scene.png'):
        assert path.stat().st_size > 0
    assert main([*args, '-o', str(tmp_path / 'lean'), '--no-animation']) == 0
    names = {p.name for p in (tmp_path / 'lean').iterdir()}
    assert 'polhodes.png' in names and not names & {movie.name, 'scene.png'}
