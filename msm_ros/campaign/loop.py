# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The control periods of B wrench-actuated closed loops, compiled: the batch engine's hot loop.

What :class:`msm_ros.campaign.batch._Group` does with arrays, for 16 bodies at a time in
vector lanes: the gyro (Rᵀω + bias + noise), the delay line, the MSM torque (eq.
tau.servo.L, :func:`~msm_ros.law.metriplectic.servo_numbers`), the |τ| limit, the peak, then
the plant over the period (:func:`msm_ros.physics.kernels.solve_lanes`, the fixed point
predicted from the last step). Threads over groups of bodies, each through a chunk of
periods; a body whose fixed point fails stops there for Python's Newton step. The same bits
as the array program (docs/campaigns.md, The compiled periods).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from msm_ros.jit import jit, parallel_range
from msm_ros.law.metriplectic import servo_numbers
from msm_ros.physics.kernels import (
    BLOCK_ROWS,
    DERIVATIVES,
    DONE,
    FAILED,
    IDLE,
    LANES,
    LIVE,
    MOMENTUM,
    RESULT,
    STATUS,
    TORQUE,
    load_field,
    predict,
    predict_lanes,
    solve,
    solve_lanes,
)
from msm_ros.typing import Array

__all__ = ['Loops', 'control_periods', 'plant_steps']

prange = parallel_range()


@jit(inline=True)
def _dot(a: float, b: float, c: float, x: float, y: float, z: float) -> float:
    """a·x + b·y + c·z summed left to right, as ``rigid_body.matvec`` and the limits sum it."""
    return a * x + b * y + c * z


@jit(inline=True)
def _einsum_dot(a: float, b: float, c: float, x: float, y: float, z: float) -> float:
    """a·x + b·y + c·z as numpy's einsum sums 3 terms: (a·x + c·z) + b·y."""
    return (a * x + c * z) + b * y


class Loops:
    """The per-body arrays :func:`control_periods` reads and updates (B bodies, s stages).

    Attributes are the kernel's arguments; see :func:`control_periods`. ``chunk`` is the
    number of periods one call runs (the columns of ``cosine``).
    """

    def __init__(self, momentum: Array, stages: int, delay: int, chunk: int) -> None:
        count = momentum.shape[0]
        self.momentum = np.array(momentum, dtype=float)
        self.derivatives = np.zeros((count, stages, 3))  # the last step's f(Y_i)
        self.stages = np.zeros((count, stages, 3))
        self.guess = np.zeros((count, stages, 3))
        self.out = np.zeros((count, 3))
        self.line = np.zeros((delay + 1, count, 3))  # gyro samples, ring of delay + 1
        self.command = np.zeros((count, 3))
        self.peak = np.zeros((count, 3))
        self.peak_square = np.zeros(count)
        self.cosine = np.zeros((count, chunk))  # |L·e_t|/|L| at each period's start
        self.failed = np.full(count, -1, dtype=np.int64)  # the substep Newton must take
        self.failed_period = np.zeros(count, dtype=np.int64)  # ... in this period


#: The rows of a group's block after the lane block's (:data:`BLOCK_ROWS`), each
#: :data:`LANES` wide: f(Y_i) of the last step (6); the true σ⁻¹'s diagonal (3); the law's σ
#: (9) and gain; the gyro's R (9, row by row) and bias (3); the |τ| limit; the target axis
#: (3); the held τ's peak (3) and |peak|² (τ itself is in the lane block's TORQUE rows);
#: this period's noise (3), gyro sample (3), the delayed sample the law takes (3), cosine;
#: whether the body moves (plant) this period, its first and last period in this call, 1
#: once its fixed point failed; then the delay line, 3 rows a slot.
(_F, _DIAGONAL, _MODEL, _GAIN, _MOUNTING, _BIAS, _LIMIT, _TARGET, _PEAK, _PEAK_SQUARE,
 _NOISE, _SAMPLE, _SEEN, _COSINE, _MOVING, _START, _END, _HALTED, _LINE) = (
    BLOCK_ROWS + offset for offset in (0, 6, 9, 18, 19, 28, 31, 32, 35, 38, 39, 42, 45, 48,
                                       49, 50, 51, 52, 53))


@jit(parallel=True)
def control_periods(first: int, last: int, start: NDArray[np.int64], steps: NDArray[np.int64],
                    delay: int, inverse: Array, diagonal: Array, model: Array, gain: Array,
                    mounting: Array, bias: Array, noise: Array, noise_row: NDArray[np.int64],
                    limit: Array, target: Array, tables: Array, extrapolation: Array,
                    count: int, h: float, tolerance: float, max_iterations: int,
                    momentum: Array, derivatives: Array, line: Array, command: Array,
                    peak: Array, peak_square: Array, cosine: Array, failed: NDArray[np.int64],
                    failed_period: NDArray[np.int64]) -> None:
    """Periods ``start[b]`` to ``last`` − 1 of every body b: sample, control, hold, plant.

    Body frame, SI: L ``momentum`` (B, 3), N·m·s; σ⁻¹ (B, 3, 3), 1/(kg·m²), and its
    ``diagonal`` (B, 3) of the true body; σ ``model`` (B, 3, 3), kg·m², and ``gain`` 2kC'
    (B,), s, of the law; the gyro's ``mounting`` R (B, 3, 3), ``bias`` (B, 3), rad/s (sensor
    frame), and ``noise`` (N, last − first, 3) with the row of each body (-1: none); the |τ|
    ``limit`` (B,), N·m (0: none); the unit target axis ``target`` (B, 3); ``command``
    (B, 3), N·m; ``count`` steps of ``h`` per period of the two-stage method (``tables``,
    ``extrapolation``). A body runs ``steps[b]`` periods; ``line``, the gyro samples, is a
    ring of ``delay`` + 1. ``cosine[b, k - first]`` gets |L·e_t|/|L| before period k (up to
    k = ``steps[b]``); ``failed`` the substep whose fixed point failed (-1: none) and
    ``failed_period`` its period, where the body stops (L and ``derivatives`` are then those
    before it). Threads over groups of :data:`LANES` bodies, whose state sits in one block
    for the call: control and plant run lane by lane (:func:`solve_lanes`).
    """
    bodies, width, slots, span = momentum.shape[0], LANES, line.shape[0], last - first
    for group in prange((bodies + width - 1) // width):
        low = group * width
        lanes = min(width, bodies - low)
        block = np.empty((_LINE + 3 * slots) * width)
        # the group's noise, period by period, and its cosines, lane by lane: the arrays of
        # all bodies are read and written along their rows, not across them each period
        noises = np.zeros(span * 3 * width)
        cosines = np.empty(width * span)
        begin = last
        for lane in range(lanes):
            b = low + lane
            failed[b] = -1
            begin = min(begin, start[b])
            _load(block, lane, b, start, steps, inverse, diagonal, model, gain, mounting, bias,
                  limit, target, momentum, derivatives, line, command, peak, peak_square)
            if noise_row[b] >= 0:
                for t in range(span):
                    for j in range(3):
                        noises[(3 * t + j) * width + lane] = noise[noise_row[b], t, j]
        for k in range(begin, last):
            t = k - first
            block[_NOISE * width:(_NOISE + 3) * width] = noises[3 * t * width:3 * (t + 1) * width]
            _control(block, lanes, float(k), _LINE + 3 * (k % slots),
                     _LINE + 3 * ((k - delay) % slots) if k >= delay else -1)
            for lane in range(lanes):
                cosines[lane * span + t] = block[_COSINE * width + lane]
            for step in range(count):
                predict_lanes(block, lanes, extrapolation, h, k > 0 or step > 0, _F)
                solve_lanes(tables, h, tolerance, max_iterations, lanes, block)
                _take(block, lanes)
                for lane in range(lanes):
                    if block[STATUS * width + lane] == FAILED:
                        failed[low + lane], failed_period[low + lane] = step, k
                        block[STATUS * width + lane] = IDLE
                        block[_HALTED * width + lane] = 1.0
        for lane in range(lanes):
            b = low + lane
            _store(block, lane, b, momentum, derivatives, line, command, peak, peak_square)
            sampled = min(steps[b], last - 1, failed_period[b] if failed[b] >= 0 else last)
            for k in range(start[b], sampled + 1):  # the periods it was sampled in
                cosine[b, k - first] = cosines[lane * span + k - first]


@jit(inline=True)
def _load(block: Array, lane: int, b: int, start: NDArray[np.int64],
          steps: NDArray[np.int64], inverse: Array, diagonal: Array, model: Array,
          gain: Array, mounting: Array, bias: Array, limit: Array, target: Array,
          momentum: Array, derivatives: Array, line: Array, command: Array, peak: Array,
          peak_square: Array) -> None:
    """Body ``b``'s numbers into lane ``lane`` of its group's block."""
    w = LANES
    load_field(block, lane, inverse[b], command[b])
    for i in range(3):
        for j in range(3):
            block[(_MODEL + 3 * i + j) * w + lane] = model[b, i, j]
            block[(_MOUNTING + 3 * i + j) * w + lane] = mounting[b, i, j]
        block[(MOMENTUM + i) * w + lane] = momentum[b, i]
        block[(_F + i) * w + lane] = derivatives[b, 0, i]
        block[(_F + 3 + i) * w + lane] = derivatives[b, 1, i]
        block[(_DIAGONAL + i) * w + lane] = diagonal[b, i]
        block[(_BIAS + i) * w + lane] = bias[b, i]
        block[(_TARGET + i) * w + lane] = target[b, i]
        block[(_PEAK + i) * w + lane] = peak[b, i]
        for slot in range(line.shape[0]):
            block[(_LINE + 3 * slot + i) * w + lane] = line[slot, b, i]
    block[_GAIN * w + lane] = gain[b]
    block[_LIMIT * w + lane] = limit[b]
    block[_PEAK_SQUARE * w + lane] = peak_square[b]
    block[_START * w + lane], block[_END * w + lane] = start[b], steps[b]
    block[_HALTED * w + lane] = 0.0


@jit(inline=True)
def _store(block: Array, lane: int, b: int, momentum: Array, derivatives: Array, line: Array,
           command: Array, peak: Array, peak_square: Array) -> None:
    """Lane ``lane``'s state back into body ``b``'s rows: L, f(Y_i), line, τ and its peak."""
    w = LANES
    for i in range(3):
        momentum[b, i] = block[(MOMENTUM + i) * w + lane]
        derivatives[b, 0, i] = block[(_F + i) * w + lane]
        derivatives[b, 1, i] = block[(_F + 3 + i) * w + lane]
        command[b, i] = block[(TORQUE + i) * w + lane]
        peak[b, i] = block[(_PEAK + i) * w + lane]
        for slot in range(line.shape[0]):
            line[slot, b, i] = block[(_LINE + 3 * slot + i) * w + lane]
    peak_square[b] = block[_PEAK_SQUARE * w + lane]


@jit(inline=True)
def _control(block: Array, lanes: int, k: float, slot: int, seen: int) -> None:
    """Period ``k``'s sampling of each lane: cosine, gyro, delay line, law, limit and peak.

    A lane moves from its first period to before its last, unless its fixed point failed
    (the caller keeps the cosines of the periods it was sampled in). The gyro's Rᵀω + bias +
    noise goes into the line at row ``slot``, and the law takes the sample at row ``seen``
    (-1: none yet, the held τ stays). A moving lane becomes LIVE with τ held (TORQUE rows),
    another IDLE, its numbers kept. The lane loops read and write rows at fixed offsets, with
    selects and no branches: LLVM runs them as vectors.
    """
    w = LANES
    for lane in range(lanes):
        end = block[_END * w + lane]
        active = (block[_START * w + lane] <= k) & (k <= end) & (block[_HALTED * w + lane] == 0.0)
        block[_MOVING * w + lane] = 1.0 if active & (k < end) else 0.0
        x, y, z = (block[MOMENTUM * w + lane], block[(MOMENTUM + 1) * w + lane],
                   block[(MOMENTUM + 2) * w + lane])
        norm = math.sqrt(x * x + y * y + z * z)  # np.linalg.norm's order
        along = abs(_einsum_dot(x, y, z, block[_TARGET * w + lane],
                                block[(_TARGET + 1) * w + lane], block[(_TARGET + 2) * w + lane]))
        block[_COSINE * w + lane] = along / norm if norm > 0.0 else 0.0
        u, v, r = (x * block[_DIAGONAL * w + lane], y * block[(_DIAGONAL + 1) * w + lane],
                   z * block[(_DIAGONAL + 2) * w + lane])
        for j in range(3):
            m = _MOUNTING + j
            block[(_SAMPLE + j) * w + lane] = _dot(
                u, v, r, block[m * w + lane], block[(m + 3) * w + lane],
                block[(m + 6) * w + lane]) + block[(_BIAS + j) * w + lane] + block[
                    (_NOISE + j) * w + lane]
    for j in range(3 * w):  # into the line's slot (a moving lane), then the law's sample
        kept = block[slot * w + j]
        block[slot * w + j] = block[_SAMPLE * w + j] if block[_MOVING * w + j % w] > 0.0 else kept
    if seen >= 0:
        block[_SEEN * w:(_SEEN + 3) * w] = block[seen * w:(seen + 3) * w]
    for lane in range(lanes):
        moving = block[_MOVING * w + lane] > 0.0
        sigma = (block[_MODEL * w + lane], block[(_MODEL + 1) * w + lane],
                 block[(_MODEL + 2) * w + lane], block[(_MODEL + 3) * w + lane],
                 block[(_MODEL + 4) * w + lane], block[(_MODEL + 5) * w + lane],
                 block[(_MODEL + 6) * w + lane], block[(_MODEL + 7) * w + lane],
                 block[(_MODEL + 8) * w + lane])
        t0, t1, t2 = servo_numbers(sigma, block[_GAIN * w + lane], block[_SEEN * w + lane],
                                   block[(_SEEN + 1) * w + lane], block[(_SEEN + 2) * w + lane])
        top = block[_LIMIT * w + lane]
        size = math.sqrt(_dot(t0, t1, t2, t0, t1, t2))
        cut = (top > 0.0) & (top < math.inf) & (size > top)
        factor = top / size if cut else 1.0
        new = moving & (seen >= 0)
        c0 = (t0 * factor if cut else t0) if new else block[TORQUE * w + lane]
        c1 = (t1 * factor if cut else t1) if new else block[(TORQUE + 1) * w + lane]
        c2 = (t2 * factor if cut else t2) if new else block[(TORQUE + 2) * w + lane]
        square = _einsum_dot(c0, c1, c2, c0, c1, c2)
        larger = moving & (square > block[_PEAK_SQUARE * w + lane])
        block[TORQUE * w + lane] = c0
        block[(TORQUE + 1) * w + lane] = c1
        block[(TORQUE + 2) * w + lane] = c2
        block[_PEAK * w + lane] = c0 if larger else block[_PEAK * w + lane]
        block[(_PEAK + 1) * w + lane] = c1 if larger else block[(_PEAK + 1) * w + lane]
        block[(_PEAK + 2) * w + lane] = c2 if larger else block[(_PEAK + 2) * w + lane]
        kept = block[_PEAK_SQUARE * w + lane]
        block[_PEAK_SQUARE * w + lane] = square if larger else kept
        block[STATUS * w + lane] = LIVE if moving else IDLE


@jit(inline=True)
def _take(block: Array, lanes: int) -> None:
    """Each DONE lane's step into its state: L(t + h), f(Y_i); LIVE again for the next."""
    w = LANES
    for lane in range(lanes):
        done = block[STATUS * w + lane] == DONE
        for j in range(3):
            kept = block[(MOMENTUM + j) * w + lane]
            block[(MOMENTUM + j) * w + lane] = block[(RESULT + j) * w + lane] if done else kept
        for j in range(6):
            kept = block[(_F + j) * w + lane]
            block[(_F + j) * w + lane] = block[(DERIVATIVES + j) * w + lane] if done else kept
        block[STATUS * w + lane] = LIVE if done else block[STATUS * w + lane]


@jit(inline=True)
def plant_steps(b: int, count: int, h: float, warm: bool, inverse: Array, held: Array,
                tables: Array, extrapolation: Array, tolerance: float, max_iterations: int,
                momentum: Array, derivatives: Array, stages: Array, guess: Array, out: Array,
                failed: NDArray[np.int64]) -> None:
    """``count`` fixed-point steps of body ``b`` (σ⁻¹ ``inverse``) from ``momentum[b]``, τ held."""
    state = momentum[b]
    for step in range(count):
        if warm or step:
            predict(extrapolation, derivatives[b], h, guess[b])
        else:
            guess[b] = 0.0
        if not solve(tables, inverse, held, state, h, guess[b], tolerance, max_iterations,
                     out[b], stages[b], derivatives[b]):
            failed[b] = step
            return
        state[0], state[1], state[2] = out[b, 0], out[b, 1], out[b, 2]
