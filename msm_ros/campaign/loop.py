# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The control periods of B wrench-actuated closed loops, compiled: the batch engine's hot loop.

Per body, as :class:`msm_ros.campaign.batch._Group` does it with arrays: the gyro (Rᵀω + bias
+ noise), the delay line, the MSM torque (eq. tau.servo.L, :func:`servo_torque`), the |τ|
limit, the peak, then the plant over the period of 16 bodies at once
(:func:`msm_ros.physics.kernels.solve_lanes`, the fixed point predicted from the last step).
Threads over groups of bodies, each through a chunk of periods; a body whose fixed point
fails stops there for Python's Newton step. The same bits as the array program
(docs/campaigns.md, The compiled periods).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from msm_ros.jit import jit, parallel_range
from msm_ros.law.metriplectic import servo_torque
from msm_ros.physics.kernels import (
    BLOCK_ROWS,
    DONE,
    FAILED,
    IDLE,
    LANES,
    LIVE,
    STATUS,
    load_field,
    load_lane,
    predict,
    solve,
    solve_lanes,
    store_lane,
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
    before it). Threads over groups of :data:`LANES` bodies, whose plants step together
    (:func:`solve_lanes`).
    """
    bodies, width = momentum.shape[0], LANES
    for group in prange((bodies + width - 1) // width):
        low = group * width
        lanes = min(width, bodies - low)
        block = np.empty(BLOCK_ROWS * width)
        begin = last
        for lane in range(lanes):
            failed[low + lane] = -1
            begin = min(begin, start[low + lane])
        for k in range(begin, last):
            for lane in range(lanes):
                b = low + lane
                moving = start[b] <= k <= steps[b] and failed[b] < 0 and _sample(
                    b, k, first, steps, delay, diagonal, model, gain, mounting, bias, noise,
                    noise_row, limit, target, momentum, line, command, peak, peak_square,
                    cosine)
                if moving:
                    load_field(block, lane, inverse[b], command[b])
                block[STATUS * width + lane] = LIVE if moving else IDLE
            for step in range(count):
                for lane in range(lanes):
                    if block[STATUS * width + lane] == LIVE:
                        load_lane(block, lane, momentum[low + lane], derivatives[low + lane],
                                  k > 0 or step > 0, extrapolation, h)
                solve_lanes(tables, h, tolerance, max_iterations, lanes, block)
                for lane in range(lanes):
                    b, status = low + lane, block[STATUS * width + lane]
                    if status == DONE:
                        store_lane(block, lane, momentum[b], derivatives[b])
                        block[STATUS * width + lane] = LIVE
                    elif status == FAILED:
                        failed[b], failed_period[b] = step, k
                        block[STATUS * width + lane] = IDLE


@jit(inline=True)
def _sample(b: int, k: int, first: int, steps: NDArray[np.int64], delay: int,
            diagonal: Array, model: Array, gain: Array, mounting: Array, bias: Array,
            noise: Array, noise_row: NDArray[np.int64], limit: Array, target: Array,
            momentum: Array, line: Array, command: Array, peak: Array, peak_square: Array,
            cosine: Array) -> bool:
    """Body ``b`` before period k: its alignment cosine and, up to its end, gyro and law.

    True when the body's plant steps over period k (k before its end).
    """
    x, y, z = momentum[b, 0], momentum[b, 1], momentum[b, 2]
    norm = math.sqrt(x * x + y * y + z * z)  # np.linalg.norm's order
    along = abs(_einsum_dot(x, y, z, target[b, 0], target[b, 1], target[b, 2]))
    cosine[b, k - first] = along / norm if norm > 0.0 else 0.0
    if k >= steps[b]:
        return False
    u, v, w = x * diagonal[b, 0], y * diagonal[b, 1], z * diagonal[b, 2]
    r, row, slots = mounting[b], noise_row[b], line.shape[0]
    sample = line[k % slots, b]  # Rᵀω + bias + noise, sensor frame
    for j in range(3):
        n = noise[row, k - first, j] if row >= 0 else 0.0
        sample[j] = _dot(u, v, w, r[0, j], r[1, j], r[2, j]) + bias[b, j] + n
    if k >= delay:
        seen = line[(k - delay) % slots, b]
        tau = servo_torque(model[b], gain[b], seen[0], seen[1], seen[2])
        top = limit[b]
        if 0.0 < top < math.inf:
            size = math.sqrt(_dot(tau[0], tau[1], tau[2], tau[0], tau[1], tau[2]))
            if size > top:
                factor = top / size
                tau = (tau[0] * factor, tau[1] * factor, tau[2] * factor)
        command[b, 0], command[b, 1], command[b, 2] = tau
    held = command[b]
    square = _einsum_dot(held[0], held[1], held[2], held[0], held[1], held[2])
    if square > peak_square[b]:
        peak[b, :] = held
        peak_square[b] = square
    return True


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
