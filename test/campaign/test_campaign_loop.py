# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The batch engine's compiled control period against its array program, bit for bit."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from msm_ros.campaign import batch
from msm_ros.campaign.batch import _Group
from msm_ros.campaign.loop import _dot
from msm_ros.campaign.schema import RESULT_FIELDS, Case
from msm_ros.jit import compiled
from msm_ros.physics.rigid_body import _matvec_floats, matvec
from msm_ros.servo.limits import limit_norms

needs_numba = pytest.mark.skipif(not compiled(), reason='numba missing or MSM_NO_JIT set')

#: Every option of a wrench group without the hold, in one group (period 0.1 s, dt 0.1 s).
WRENCH = [Case(gain=0.3, duration=20.0),
          Case(gain=-0.2, duration=12.3, gyro_noise_std=1e-3, seed=1),
          Case(gain=0.3, duration=20.0, gyro_noise_std=1e-3, seed=2,
               mounting_error=(0.0, 0.02, 0.01)),
          Case(gain=0.5, duration=20.0, torque_limit=2e-3, gyro_bias=(1e-3, -2e-3, 5e-4)),
          Case(gain=-0.5, duration=15.0, model_inertia=(11.0, 5.0, 0.9),
               initial_angular_momentum=(0.1, 0.1, 1.0), inertia=(10.5, 4.0, 1.2)),
          Case(gain=0.0, duration=10.0)]


def _same(a: dict[str, float], b: dict[str, float]) -> bool:
    return all(np.array_equal(a[name], b[name], equal_nan=True) for name in RESULT_FIELDS)


def _both(cases: list[Case]) -> tuple[list[dict[str, float]], list[dict[str, float]], int]:
    """(compiled rows, array-program rows, Newton steps of the compiled loop)."""
    loop = _Group(cases)
    assert loop.compiled_loop
    rows = loop.run()
    return rows, _Group(cases).run(arrays=True), loop.newton_steps


@needs_numba
def test_compiled_period_gives_the_array_programs_bits():
    rows, reference, _ = _both(WRENCH)
    assert all(_same(a, b) for a, b in zip(rows, reference, strict=True))


@needs_numba
@pytest.mark.parametrize('options', [{'latency': 0.3}, {'control_period': 0.2, 'dt': 0.05}],
                         ids=['delay_line', 'substeps'])
def test_compiled_period_keeps_the_bits_with(options):
    cases = [replace(case, **options) for case in WRENCH[:4]]
    rows, reference, _ = _both(cases)
    assert all(_same(a, b) for a, b in zip(rows, reference, strict=True))


@needs_numba
def test_a_failed_fixed_point_takes_newton_steps_with_the_same_bits():
    fast = [Case(gain=0.05, duration=2.0, initial_angular_momentum=(18.0, 10.0, 6.0)),
            Case(gain=0.05, duration=2.0)]
    rows, reference, newton = _both(fast)
    assert newton > 0
    assert all(_same(a, b) for a, b in zip(rows, reference, strict=True))


@needs_numba
def test_chunks_of_a_few_periods_keep_the_bits_across_newton_and_the_delay_line(monkeypatch):
    """A body failing at a chunk's last period goes on in the next call, with its noise."""
    fast = [Case(gain=0.05, initial_angular_momentum=L) for L in ((15.0, 9.0, 5.0),
                                                                   (12.0, 8.0, 5.0))]
    cases = [replace(case, latency=0.3, duration=1.3 if case.seed == 1 else 2.0)
             for case in [*WRENCH, *fast]]
    whole, reference, newton = _both(cases)
    monkeypatch.setattr(batch, 'NOISE_BLOCK', 3)
    monkeypatch.setattr(batch, 'CHUNK_VALUES', 1)
    chunked = _Group(cases)
    assert chunked.noise.length == 3
    rows = chunked.run()
    assert newton > 0 and chunked.newton_steps == newton
    assert all(_same(a, b) and _same(a, c)
               for a, b, c in zip(rows, whole, reference, strict=True))


@needs_numba
def test_the_array_program_does_not_step_a_body_past_its_end():
    """A stiff body that ended does not fail the run of the others (its step is not taken)."""
    cases = [Case(gain=0.05, duration=2.0, initial_angular_momentum=(15.0, 9.0, 5.0),
                  latency=0.3), Case(gain=0.3, duration=20.0, latency=0.3)]
    rows, reference, newton = _both(cases)
    assert newton > 0 and reference[0]['steps'] == 20.0
    assert all(_same(a, b) for a, b in zip(rows, reference, strict=True))


def test_the_kernels_dot_is_the_array_programs_left_to_right_sum():
    """The gyro's Rᵀω and |τ|: the kernel's order is matvec's and limit_norms', not BLAS's."""
    rng = np.random.default_rng(3)
    rows, matrices = rng.normal(size=(300, 3)), rng.normal(size=(300, 3, 3))
    by_rows = matvec(matrices, rows).tolist()
    assert by_rows == [[_dot(*m[j], *v) for j in range(3)]
                       for m, v in zip(matrices.tolist(), rows.tolist(), strict=True)]
    assert by_rows == [list(_matvec_floats(m.ravel().tolist(), v.tolist()))
                       for m, v in zip(matrices, rows, strict=True)]
    assert [matvec(m, v).tolist() for m, v in zip(matrices, rows, strict=True)] == by_rows
    limited, saturated = limit_norms(rows, 0.5)
    norms = [math.sqrt(_dot(x, y, z, x, y, z)) for x, y, z in rows.tolist()]
    assert saturated.tolist() == [n > 0.5 for n in norms]
    assert limited[saturated].tolist() == [
        (v * (0.5 / n)).tolist() for v, n in zip(rows, norms, strict=True) if n > 0.5]


def test_settling_from_cosines_near_the_aligned_bound_takes_the_angle_itself():
    """Cosines within ulps of cos(ALIGNED_DEG) are judged by their arccos, as one sample is."""
    from msm_ros.campaign.schema import ALIGNED_DEG
    bound = math.cos(math.radians(ALIGNED_DEG))
    near = [float(v) for v in bound + np.arange(-40, 41) * np.spacing(bound)]
    far = [0.5, 0.9, 1.0, bound - 2e-9, bound + 2e-9]
    rng = np.random.default_rng(8)
    cosines = rng.choice(near + far, size=(len(near), 30))
    cosines[:, -1] = near  # each body's last sample: one of the near cosines
    cases = [Case(gain=0.3, duration=2.9) for _ in near]
    chunked, sampled = _Group(cases), _Group(cases)
    chunked._settle(0, 30, cosines)
    angles = np.degrees(np.arccos(np.clip(cosines, 0.0, 1.0)))
    for k in range(30):  # one sample at a time, from the angles
        sampled._record(k, (angles[:, k] >= ALIGNED_DEG)[:, None],
                        lambda rows, _, k=k: angles[rows, k])
    assert {bool(a >= ALIGNED_DEG) for a in angles[:, -1]} == {True, False}
    assert chunked.settled.tolist() == sampled.settled.tolist()
    assert chunked.final_angle.tolist() == sampled.final_angle.tolist() == angles[:, -1].tolist()
