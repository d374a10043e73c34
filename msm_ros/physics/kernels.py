# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The plant's compiled kernels: Euler's equations under a held torque, Gauss–Legendre stepped.

dL/dt = L × σ⁻¹L + τ (eq. MPdotL, the servo term replaced by the held τ; body frame, SI) by the
s-stage fixed point (Banach stop, Newton's turn when it stops contracting), the exact audit
h Σ b_i τ·ω(Y_i) and the Magnus-4 attitude. One source for one body (:func:`advance`, the
nodes' float path and ``run_case``) and B bodies (:func:`solve_batch` and ``run_batch``'s
compiled periods, 16 bodies in vector lanes by :func:`solve_lanes`): one two-stage iteration,
:func:`_iterate_two`, and one verdict, :func:`_stop`, for all. Compiled by numba
(:func:`msm_ros.jit.jit`), or run as Python with the same bits. Why numba, the cache, the
figures: docs/performance.md (Compiled kernels).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from msm_ros.jit import jit, parallel_range
from msm_ros.physics.attitude import compose, magnus_quaternion
from msm_ros.typing import Array, Vector3

__all__ = ['euler_field', 'solve', 'predict', 'pack', 'state_vector', 'advance', 'book',
           'work_estimate', 'gyro', 'solve_batch', 'attitude_batch', 'gauss_weights', 'STATE_SIZE',
           'Torque', 'solve_lanes', 'load_field', 'load_lane', 'predict_lanes', 'store_lane',
           'LANES', 'BLOCK_ROWS', 'INVERSE', 'TORQUE', 'MOMENTUM', 'GUESS', 'STATUS', 'RESULT',
           'DERIVATIVES', 'LIVE', 'DONE', 'FAILED', 'IDLE']

#: A fixed-point correction that stops shrinking this close to the tolerance is round-off.
_STALL = 16.0
#: :func:`advance`'s state vector: L (3), q (x, y, z, w), servo work and work estimate (J),
#: the last step's h (s; NaN before the first); then the stage derivatives and scratch.
STATE_SIZE = 10
#: :func:`pack`'s model: the tolerance and iteration limit, then σ⁻¹ and the tables.
_HEAD = 11

prange = parallel_range()
#: A held torque, N·m: 3 floats (the ahead-of-time :func:`advance` and :func:`book`) or an
#: array (3,).
Torque = Array | Vector3


@jit(inline=True)
def euler_field(inverse: Array, torque: Torque, x: float, y: float,
                z: float) -> tuple[float, float, float]:
    """L × ω + τ with ω = σ⁻¹L, N·m, of one L = (x, y, z); σ⁻¹ (3, 3), τ (3,)."""
    return _field(_numbers(inverse, torque), x, y, z)


@jit(inline=True)
def _numbers(inverse: Array, torque: Torque) -> tuple[float, ...]:
    """:func:`_field`'s 12 numbers: σ⁻¹ (3, 3) row by row, then τ."""
    return (inverse[0, 0], inverse[0, 1], inverse[0, 2], inverse[1, 0], inverse[1, 1],
            inverse[1, 2], inverse[2, 0], inverse[2, 1], inverse[2, 2], torque[0], torque[1],
            torque[2])


@jit(inline=True)
def _field(c: tuple[float, ...], x: float, y: float, z: float) -> tuple[float, float, float]:
    """:func:`euler_field` of the 12 numbers ``c``: σ⁻¹ row by row, then τ."""
    u = c[0] * x + c[1] * y + c[2] * z
    v = c[3] * x + c[4] * y + c[5] * z
    w = c[6] * x + c[7] * y + c[8] * z
    return y * w - z * v + c[9], z * u - x * w + c[10], x * v - y * u + c[11]


@jit(inline=True)
def _combine(table: Array, row: int, vectors: Array, h: float) -> tuple[float, float, float]:
    """H Σ_j table[row, j] v_j of the 3-vectors ``vectors`` (s, 3), summed in j order."""
    a = b = c = 0.0
    for j in range(vectors.shape[0]):
        weight = table[row, j]
        a += weight * vectors[j, 0]
        b += weight * vectors[j, 1]
        c += weight * vectors[j, 2]
    return h * a, h * b, h * c


@jit(inline=True)
def predict(extrapolation: Array, derivatives: Array, h: float, z: Array) -> None:
    """Z_i = h Σ_j E_ij F_j into ``z`` (s, 3): the next step's guess from this one's F_j."""
    for i in range(extrapolation.shape[0]):
        z[i, 0], z[i, 1], z[i, 2] = _combine(extrapolation, i, derivatives, h)


@jit(inline=True)
def _largest(a: float, b: float, c: float) -> float:
    """max(a, b, c) as Python's max picks it (the first of equals)."""
    top = a
    if b > top:
        top = b
    if c > top:
        top = c
    return top


@jit(inline=True)
def _stop(change: float, previous: float, rate: float, scale: float) -> tuple[int, float]:
    """The fixed point's verdict on a correction ``change``: 1 done, 0 go on, -1 Newton's turn.

    Done when the Banach bound θ/(1−θ)·Δ (θ the largest contraction seen, ``rate``) or Δ is
    within ``scale``, or Δ stopped shrinking within a few ulps of it (round-off); Newton's
    when it stopped shrinking above that. Returns the verdict and the updated θ. Selects, no
    branches: :func:`solve_lanes` runs it on a vector of lanes.
    """
    shrinking = change < previous
    ratio = change / previous if previous > 0.0 else 0.0  # 0 after the first iteration
    rate = ratio if shrinking & (ratio > rate) else rate
    done = (change <= scale) | ((rate > 0.0) & (rate * change <= (1.0 - rate) * scale))
    stalled = -1 if change > _STALL * scale else 1  # within a few ulps: round-off
    return ((1 if done else 0) if shrinking else stalled), rate


@jit(inline=True)
def solve(tables: Array, inverse: Array, torque: Torque, y: Array, h: float, z: Array,
          tolerance: float, max_iterations: int, out: Array, stages: Array,
          derivatives: Array) -> bool:
    """One step of L' = L × σ⁻¹L + τ from L = ``y`` by the fixed point Z_i = h Σ_j a_ij f(y + Z_j).

    ``tables`` (s + 1, s): the Butcher matrix A, then the weights b; ``z`` (s, 3): the first
    guess of Z (overwritten). Converged (:func:`_stop`, ``tolerance`` × max|y|): L(t + h) into
    ``out`` (3,), Y_i and f(Y_i) into ``stages``, ``derivatives`` (s, 3), True. False when the
    iteration stops contracting or runs out (Newton's turn: the caller's). The two-stage
    method, the plant's default, runs :func:`_solve_two`: the same iteration with its 12
    numbers in registers, 2.8 times faster, with :func:`_solve_any`'s bits
    (test/physics/test_kernels.py).
    """
    if z.shape[0] == 2:
        return _solve_two(tables, inverse, torque, y, h, z, tolerance, max_iterations, out,
                          stages, derivatives)
    return _solve_any(tables, inverse, torque, y, h, z, tolerance, max_iterations, out, stages,
                      derivatives)


@jit(inline=True)
def _solve_any(tables: Array, inverse: Array, torque: Torque, y: Array, h: float, z: Array,
               tolerance: float, max_iterations: int, out: Array, stages: Array,
               derivatives: Array) -> bool:
    """:func:`solve` of any stage count s, on (s, 3) arrays."""
    s = z.shape[0]
    y1, y2, y3 = y[0], y[1], y[2]
    scale = tolerance * (_largest(abs(y1), abs(y2), abs(y3)) + 1e-300)
    previous, rate = math.inf, 0.0
    for _ in range(max_iterations):
        for j in range(s):
            derivatives[j, 0], derivatives[j, 1], derivatives[j, 2] = euler_field(
                inverse, torque, y1 + z[j, 0], y2 + z[j, 1], y3 + z[j, 2])
        change = 0.0
        for i in range(s):  # the new Z into stages (scratch until converged)
            a, b, c = _combine(tables, i, derivatives, h)
            stages[i, 0], stages[i, 1], stages[i, 2] = a, b, c
            d = _largest(abs(a - z[i, 0]), abs(b - z[i, 1]), abs(c - z[i, 2]))
            if i == 0 or d > change:
                change = d
        verdict, rate = _stop(change, previous, rate, scale)
        if verdict < 0:
            return False
        if verdict:
            # y advances with f at the final stages (a leftover in the stage equations
            # would drift H by ~h·|∇H|·change per step)
            for i in range(s):
                stages[i, 0] += y1
                stages[i, 1] += y2
                stages[i, 2] += y3
                derivatives[i, 0], derivatives[i, 1], derivatives[i, 2] = euler_field(
                    inverse, torque, stages[i, 0], stages[i, 1], stages[i, 2])
            a, b, c = _combine(tables, s, derivatives, h)
            out[0], out[1], out[2] = y1 + a, y2 + b, y3 + c
            return True
        z[:, :] = stages
        previous = change
    return False


@jit(inline=True)
def _iterate_two(a: tuple[float, float, float, float], h: float, c: tuple[float, ...],
                 y1: float, y2: float, y3: float, p1: float, p2: float, p3: float, q1: float,
                 q2: float, q3: float) -> tuple[float, float, float, float, float, float, float]:
    """One fixed-point iteration of a two-stage method: the new Z_1, Z_2 and the change.

    ``a`` = (a11, a12, a21, a22); ``c``: :func:`_field`'s numbers; Z = (p, q) from y.
    """
    f1, f2, f3 = _field(c, y1 + p1, y2 + p2, y3 + p3)
    g1, g2, g3 = _field(c, y1 + q1, y2 + q2, y3 + q3)
    # _combine's order: h · ((0 + a_i1 f) + a_i2 g)
    n1, n2, n3 = (h * (0.0 + a[0] * f1 + a[1] * g1), h * (0.0 + a[0] * f2 + a[1] * g2),
                  h * (0.0 + a[0] * f3 + a[1] * g3))
    m1, m2, m3 = (h * (0.0 + a[2] * f1 + a[3] * g1), h * (0.0 + a[2] * f2 + a[3] * g2),
                  h * (0.0 + a[2] * f3 + a[3] * g3))
    change = _largest(abs(n1 - p1), abs(n2 - p2), abs(n3 - p3))
    other = _largest(abs(m1 - q1), abs(m2 - q2), abs(m3 - q3))
    return n1, n2, n3, m1, m2, m3, (other if other > change else change)


@jit(inline=True)
def _end_two(weights: tuple[float, float], h: float, c: tuple[float, ...], y1: float,
             y2: float, y3: float, p1: float, p2: float, p3: float, q1: float, q2: float,
             q3: float) -> tuple[float, ...]:
    """L(t + h), Y_1, Y_2, f(Y_1), f(Y_2) (15 numbers) of a converged two-stage Z = (p, q).

    y advances with f at the final stages (a leftover in the stage equations would drift H
    by ~h·|∇H|·change per step).
    """
    u1, u2, u3, v1, v2, v3 = p1 + y1, p2 + y2, p3 + y3, q1 + y1, q2 + y2, q3 + y3
    f1, f2, f3 = _field(c, u1, u2, u3)
    g1, g2, g3 = _field(c, v1, v2, v3)
    b1, b2 = weights
    return (y1 + h * (0.0 + b1 * f1 + b2 * g1), y2 + h * (0.0 + b1 * f2 + b2 * g2),
            y3 + h * (0.0 + b1 * f3 + b2 * g3), u1, u2, u3, v1, v2, v3, f1, f2, f3, g1, g2, g3)


@jit(inline=True)
def _solve_two(tables: Array, inverse: Array, torque: Torque, y: Array, h: float, z: Array,
               tolerance: float, max_iterations: int, out: Array, stages: Array,
               derivatives: Array) -> bool:
    """:func:`solve` of a two-stage method, Z and f(y + Z) in locals: the same operations."""
    c = _numbers(inverse, torque)
    a = (tables[0, 0], tables[0, 1], tables[1, 0], tables[1, 1])
    y1, y2, y3 = y[0], y[1], y[2]
    scale = tolerance * (_largest(abs(y1), abs(y2), abs(y3)) + 1e-300)
    previous, rate = math.inf, 0.0
    p1, p2, p3, q1, q2, q3 = z[0, 0], z[0, 1], z[0, 2], z[1, 0], z[1, 1], z[1, 2]
    for _ in range(max_iterations):
        n1, n2, n3, m1, m2, m3, change = _iterate_two(a, h, c, y1, y2, y3, p1, p2, p3, q1,
                                                      q2, q3)
        verdict, rate = _stop(change, previous, rate, scale)
        if verdict < 0:
            return False
        p1, p2, p3, q1, q2, q3 = n1, n2, n3, m1, m2, m3
        if verdict:
            e = _end_two((tables[2, 0], tables[2, 1]), h, c, y1, y2, y3, p1, p2, p3, q1, q2,
                         q3)
            out[0], out[1], out[2] = e[0], e[1], e[2]
            stages[0, 0], stages[0, 1], stages[0, 2] = e[3], e[4], e[5]
            stages[1, 0], stages[1, 1], stages[1, 2] = e[6], e[7], e[8]
            derivatives[0, 0], derivatives[0, 1], derivatives[0, 2] = e[9], e[10], e[11]
            derivatives[1, 0], derivatives[1, 1], derivatives[1, 2] = e[12], e[13], e[14]
            return True
        previous = change
    return False


#: Bodies one :func:`solve_lanes` call steps together: the lane loop's stride is a constant,
#: so LLVM vectorizes it (16 doubles: two AVX-512 or four AVX2 registers a row).
LANES = 16
#: The rows of a lane block (each :data:`LANES` wide): σ⁻¹ (9, row by row) and τ (3); y; Z
#: (6); the fixed point's last change, θ and scale; the lane's status; then L(t + h), Y_1, Y_2,
#: f(Y_1), f(Y_2) (15).
BLOCK_ROWS = 40
INVERSE, TORQUE, MOMENTUM, GUESS, _PREVIOUS, _RATE, _SCALE, STATUS, RESULT = (
    0, 9, 12, 15, 21, 22, 23, 24, 25)
#: f(Y_1), f(Y_2) of the result rows: the last step's until the step writes its own.
DERIVATIVES = RESULT + 9
#: A lane's status: stepping, stepped, Newton's turn (its L untouched), no step.
LIVE, DONE, FAILED, IDLE = 0.0, 1.0, -1.0, 2.0


@jit(inline=True)
def load_field(block: Array, lane: int, inverse: Array, torque: Torque) -> None:
    """Lane ``lane`` of a lane block gets σ⁻¹ (3, 3) and the held τ (rows 0–11)."""
    w = LANES
    for j in range(9):
        block[(INVERSE + j) * w + lane] = inverse[j // 3, j % 3]
    for j in range(3):
        block[(TORQUE + j) * w + lane] = torque[j]


@jit(inline=True)
def load_lane(block: Array, lane: int, y: Array, derivatives: Array) -> None:
    """Lane ``lane`` of a lane block gets L = ``y`` and the last step's f(Y_i), LIVE.

    ``derivatives`` (2, 3) go into rows :data:`DERIVATIVES`, until the step writes them. σ⁻¹
    and τ: :func:`load_field`; the first guess: :func:`predict_lanes`.
    """
    w = LANES
    for j in range(3):
        block[(MOMENTUM + j) * w + lane] = y[j]
        block[(DERIVATIVES + j) * w + lane] = derivatives[0, j]
        block[(DERIVATIVES + 3 + j) * w + lane] = derivatives[1, j]
    block[STATUS * w + lane] = LIVE


@jit(inline=True)
def predict_lanes(block: Array, lanes: int, extrapolation: Array, h: float, warm: bool,
                  source: int) -> None:
    """Each lane's first guess Z_i = h Σ_j E_ij f(Y_j), summed as :func:`predict` sums it.

    The two f(Y_j) are the 6 rows from row ``source``; Z is 0 unless ``warm``.
    """
    w = LANES
    for lane in range(lanes):
        for i in range(2):
            for j in range(3):
                total = 0.0
                total += extrapolation[i, 0] * block[(source + j) * w + lane]
                total += extrapolation[i, 1] * block[(source + 3 + j) * w + lane]
                block[(GUESS + 3 * i + j) * w + lane] = h * total if warm else 0.0


@jit(inline=True)
def store_lane(block: Array, lane: int, y: Array, derivatives: Array) -> None:
    """A DONE lane's step into its body: L(t + h) into ``y``, f(Y_i) into ``derivatives``."""
    w = LANES
    for j in range(3):
        y[j] = block[(RESULT + j) * w + lane]
    for i in range(2):
        for j in range(3):
            derivatives[i, j] = block[(DERIVATIVES + 3 * i + j) * w + lane]


@jit(inline=True)
def _lane_field(block: Array, lane: int) -> tuple[float, ...]:
    """:func:`_field`'s 12 numbers of lane ``lane`` of a lane block."""
    w = LANES
    return (block[lane], block[w + lane], block[2 * w + lane], block[3 * w + lane],
            block[4 * w + lane], block[5 * w + lane], block[6 * w + lane], block[7 * w + lane],
            block[8 * w + lane], block[9 * w + lane], block[10 * w + lane],
            block[11 * w + lane])


@jit(inline=True)
def _lane_state(block: Array, lane: int) -> tuple[float, ...]:
    """The L (3) and the guess Z = (p, q) (6) of lane ``lane`` of a lane block."""
    w, y, z = LANES, MOMENTUM * LANES + lane, GUESS * LANES + lane
    return (block[y], block[y + w], block[y + 2 * w], block[z], block[z + w],
            block[z + 2 * w], block[z + 3 * w], block[z + 4 * w], block[z + 5 * w])


@jit(inline=True)
def solve_lanes(tables: Array, h: float, tolerance: float, max_iterations: int, lanes: int,
                block: Array) -> None:
    """:func:`_solve_two` of each LIVE lane of ``block`` (:data:`BLOCK_ROWS` × :data:`LANES`).

    The first ``lanes`` lanes hold one body each: σ⁻¹, τ, y and the first guess Z in their
    rows. All iterate together, each stopping at its own verdict (its numbers are then kept),
    so a lane gets :func:`_solve_two`'s bits. A LIVE lane ends DONE, with its 15 results from
    row ``RESULT``, or FAILED.
    """
    width = LANES
    a = (tables[0, 0], tables[0, 1], tables[1, 0], tables[1, 1])
    for lane in range(lanes):
        y1, y2, y3 = _lane_state(block, lane)[:3]
        block[_SCALE * width + lane] = tolerance * (_largest(abs(y1), abs(y2), abs(y3))
                                                    + 1e-300)
        block[_PREVIOUS * width + lane] = math.inf
        block[_RATE * width + lane] = 0.0
    for _ in range(max_iterations):
        alive = 0
        for lane in range(lanes):
            y1, y2, y3, p1, p2, p3, q1, q2, q3 = _lane_state(block, lane)
            n1, n2, n3, m1, m2, m3, change = _iterate_two(a, h, _lane_field(block, lane), y1,
                                                          y2, y3, p1, p2, p3, q1, q2, q3)
            z = GUESS * width + lane
            previous = block[_PREVIOUS * width + lane]
            rate = block[_RATE * width + lane]
            verdict, next_rate = _stop(change, previous, rate, block[_SCALE * width + lane])
            status = block[STATUS * width + lane]
            live = status == LIVE
            block[z] = n1 if live else p1
            block[z + width] = n2 if live else p2
            block[z + 2 * width] = n3 if live else p3
            block[z + 3 * width] = m1 if live else q1
            block[z + 4 * width] = m2 if live else q2
            block[z + 5 * width] = m3 if live else q3
            block[_PREVIOUS * width + lane] = change if live else previous
            block[_RATE * width + lane] = next_rate if live else rate
            verdict_status = DONE if verdict > 0 else (FAILED if verdict < 0 else LIVE)
            status = verdict_status if live else status
            block[STATUS * width + lane] = status
            alive += 1 if status == LIVE else 0
        if alive == 0:
            break
    weights = (tables[2, 0], tables[2, 1])
    for lane in range(lanes):
        status = block[STATUS * width + lane]
        block[STATUS * width + lane] = FAILED if status == LIVE else status  # ran out
        y1, y2, y3, p1, p2, p3, q1, q2, q3 = _lane_state(block, lane)
        e = _end_two(weights, h, _lane_field(block, lane), y1, y2, y3, p1, p2, p3, q1, q2, q3)
        for i in range(15):
            block[(RESULT + i) * width + lane] = e[i]


@jit(inline=True)
def _omega(inverse: Array, x: float, y: float, z: float) -> tuple[float, float, float]:
    """ω = σ⁻¹L, rad/s, of one L = (x, y, z)."""
    return (inverse[0, 0] * x + inverse[0, 1] * y + inverse[0, 2] * z,
            inverse[1, 0] * x + inverse[1, 1] * y + inverse[1, 2] * z,
            inverse[2, 0] * x + inverse[2, 1] * y + inverse[2, 2] * z)


@jit(inline=True)
def _gauss_omega(inverse: Array, gauss: Array, point: int, y: Array,
                 stages: Array) -> tuple[float, float, float]:
    """ω at Gauss point ``point`` (0 or 1) of the step from ``y`` with stage values ``stages``.

    ``gauss`` (2, s + 1) weighs (y, Y_1, …, Y_s) into the collocation polynomial's value there
    (y: the first 3 entries of ``y``); empty for the 2-stage method, whose stages sit at the
    Gauss points.
    """
    if gauss.shape[0] == 0:
        return _omega(inverse, stages[point, 0], stages[point, 1], stages[point, 2])
    a, b, c = gauss[point, 0] * y[0], gauss[point, 0] * y[1], gauss[point, 0] * y[2]
    for k in range(stages.shape[0]):
        weight = gauss[point, k + 1]
        a += weight * stages[k, 0]
        b += weight * stages[k, 1]
        c += weight * stages[k, 2]
    return _omega(inverse, a, b, c)


@jit(inline=True, signature='void(f8[:, :], f8[:, :], f8[:, :], UniTuple(f8, 3), f8[:], f8[:], '
                            'f8[:, :], f8)')
def book(tables: Array, gauss: Array, inverse: Array, torque: Torque, state: Array, y: Array,
         stages: Array, h: float) -> None:
    """Book one accepted step from L = ``y``: L(t + h) = y, servo work, attitude into ``state``.

    ``state`` (:data:`STATE_SIZE`): L, q (x, y, z, w), servo work h Σ b_i τ·ω(Y_i) (J), ….
    """
    s = stages.shape[0]
    total = 0.0
    for i in range(s):
        w1, w2, w3 = _omega(inverse, stages[i, 0], stages[i, 1], stages[i, 2])
        total += tables[s, i] * (torque[0] * w1 + torque[1] * w2 + torque[2] * w3)
    state[7] += h * total
    rotation = magnus_quaternion(_gauss_omega(inverse, gauss, 0, state, stages),
                                 _gauss_omega(inverse, gauss, 1, state, stages), h)
    q = compose((state[3], state[4], state[5], state[6]), rotation)
    state[0], state[1], state[2] = y[0], y[1], y[2]
    state[3], state[4], state[5], state[6] = q[0], q[1], q[2], q[3]


@jit(signature='UniTuple(f8, 7)(f8[::1], f8[::1])')
def gyro(model: Array, state: Array) -> tuple[float, float, float, float, float, float, float]:
    """ω = σ⁻¹L (eq. omegaL; rad/s, body frame) and q (x, y, z, w) of ``state``: a gyro sample.

    ``model``: :func:`pack`; ``state``: :func:`state_vector`. One call for what a sample reads.
    """
    u, v, w = _omega(model[2:_HEAD].reshape(3, 3), state[0], state[1], state[2])
    return u, v, w, state[3], state[4], state[5], state[6]


@jit(inline=True)
def work_estimate(inverse: Array, torque: Torque, momentum: Array, half_square: float) -> float:
    """½h² τ·σ⁻¹(L × ω + τ), J: the hold's leading energy change (``half_square`` = ½h²)."""
    a, b, c = euler_field(inverse, torque, momentum[0], momentum[1], momentum[2])
    u, v, w = _omega(inverse, a, b, c)
    return half_square * (torque[0] * u + torque[1] * v + torque[2] * w)


def state_vector(stages: int) -> Array:
    """:func:`advance`'s state: :data:`STATE_SIZE`, s stage derivatives, scratch; no last h."""
    state = np.zeros(STATE_SIZE + 9 * stages + 6)
    state[9] = math.nan
    return state


def pack(inverse: Array, tables: Array, extrapolation: Array, gauss: Array, tolerance: float,
         max_iterations: int) -> Array:
    """One body's constants for :func:`advance`: the solver's limits, σ⁻¹, A and b, E, Gauss."""
    return np.concatenate([[tolerance, max_iterations], inverse.ravel(), tables.ravel(),
                           extrapolation.ravel(), gauss.ravel()])


def gauss_weights(model: Array, stages: int) -> Array:
    """The Gauss-point weights (2, s + 1) inside a :func:`pack` model (a view)."""
    return model[_HEAD + (2 * stages + 1) * stages:].reshape(-1, stages + 1)


@jit(signature='i8(f8[::1], UniTuple(f8, 3), f8[::1], f8, i8, f8)')
def advance(model: Array, torque: Torque, state: Array, h: float, count: int,
            half_square: float) -> int:
    """Up to ``count`` steps of h with τ held, booked into ``state`` (:func:`book`).

    ``model``: :func:`pack`; ``state``: :func:`state_vector`. First adds :func:`work_estimate`
    over the period (``half_square`` = ½ period², J) to ``state[8]``; the last step's stage
    derivatives after the state (when its h was this h: they predict the first guess) are
    overwritten by each step's. Returns the steps done: fewer than ``count`` when the fixed
    point failed (Newton's turn for the next one). Two arrays and scalars, no allocation:
    each argument costs the call ~0.05–0.1 µs.
    """
    s = (state.shape[0] - STATE_SIZE - 6) // 9
    tolerance, max_iterations = model[0], int(model[1])
    inverse = model[2:_HEAD].reshape(3, 3)
    tables = model[_HEAD:_HEAD + (s + 1) * s].reshape(s + 1, s)
    extrapolation = model[_HEAD + (s + 1) * s:_HEAD + (2 * s + 1) * s].reshape(s, s)
    gauss = model[_HEAD + (2 * s + 1) * s:].reshape(-1, s + 1)
    warm = state[9] == h
    first = STATE_SIZE
    previous = state[first:first + 3 * s].reshape(s, 3)
    z = state[first + 3 * s:first + 6 * s].reshape(s, 3)
    stages = state[first + 6 * s:first + 9 * s].reshape(s, 3)
    out, y = state[first + 9 * s:first + 9 * s + 3], state[first + 9 * s + 3:]
    state[8] += work_estimate(inverse, torque, state, half_square)
    for k in range(count):
        y[0], y[1], y[2] = state[0], state[1], state[2]
        if warm:
            predict(extrapolation, previous, h, z)
        else:
            z[:, :] = 0.0
        if not solve(tables, inverse, torque, y, h, z, tolerance, max_iterations, out, stages,
                     previous):
            return k
        book(tables, gauss, inverse, torque, state, out, stages, h)
        state[9] = h
        warm = True
    return count


@jit(parallel=True)
def solve_batch(tables: Array, extrapolation: Array, inverse: Array, torque: Array, y: Array,
                h: float, previous: Array, warm: bool, tolerance: float, max_iterations: int,
                out: Array, stages: Array, derivatives: Array,
                solved: NDArray[np.bool_]) -> None:
    """:func:`solve` of each of B bodies: σ⁻¹ (B, 3, 3), τ and y (B, 3), threads over rows.

    Two stages: 16 rows at a time by :func:`solve_lanes`, with the same bits.

    ``previous`` (B, s, 3): stage derivatives of the last step (``warm``: the first guess);
    L(t + h) into ``out`` (B, 3), Y_i and f(Y_i) into ``stages``, ``derivatives`` (B, s, 3),
    and ``solved`` (B,) False for the rows that need Newton. ``previous`` may be
    ``derivatives`` itself: each row reads its guess before it writes.
    """
    count, s = y.shape[0], tables.shape[1]
    if s == 2:  # 16 rows at a time in vector lanes, each with solve's bits
        for group in prange((count + LANES - 1) // LANES):
            _solve_group(group * LANES, tables, extrapolation, inverse, torque, y, h, previous,
                         warm, tolerance, max_iterations, out, stages, derivatives, solved)
        return
    z = np.zeros((count, s, 3))  # one allocation, not one per row
    for b in prange(count):
        if warm:
            predict(extrapolation, previous[b], h, z[b])
        solved[b] = solve(tables, inverse[b], torque[b], y[b], h, z[b], tolerance,
                          max_iterations, out[b], stages[b], derivatives[b])


@jit(inline=True)
def _solve_group(low: int, tables: Array, extrapolation: Array, inverse: Array,
                 torque: Array, y: Array, h: float, previous: Array, warm: bool,
                 tolerance: float, max_iterations: int, out: Array, stages: Array,
                 derivatives: Array, solved: NDArray[np.bool_]) -> None:
    """:func:`solve_batch` of rows ``low`` to ``low`` + 15 (two stages): :func:`solve_lanes`."""
    width = LANES
    lanes = min(width, y.shape[0] - low)
    block = np.empty(BLOCK_ROWS * width)
    for lane in range(lanes):
        b = low + lane
        load_field(block, lane, inverse[b], torque[b])
        load_lane(block, lane, y[b], previous[b])
    predict_lanes(block, lanes, extrapolation, h, warm, DERIVATIVES)
    solve_lanes(tables, h, tolerance, max_iterations, lanes, block)
    for lane in range(lanes):
        b = low + lane
        solved[b] = block[STATUS * width + lane] == DONE
        if solved[b]:
            store_lane(block, lane, out[b], derivatives[b])
            for i in range(2):
                for j in range(3):
                    stages[b, i, j] = block[(RESULT + 3 + 3 * i + j) * width + lane]


@jit(parallel=True)
def attitude_batch(inverse: Array, quaternion: Array, stages: Array, h: float) -> None:
    """Each body's attitude ``quaternion`` (B, 4) advanced over h from its 2 stages (B, 2, 3)."""
    for b in prange(quaternion.shape[0]):
        q = quaternion[b]
        one = _omega(inverse[b], stages[b, 0, 0], stages[b, 0, 1], stages[b, 0, 2])
        two = _omega(inverse[b], stages[b, 1, 0], stages[b, 1, 1], stages[b, 1, 2])
        q[0], q[1], q[2], q[3] = compose((q[0], q[1], q[2], q[3]),
                                         magnus_quaternion(one, two, h))
