# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``default_rng(seed)``'s starting state for many seeds at once: numpy's seeding, vectorized.

A Generator costs ~12 µs to build, most of it ``SeedSequence``'s hashing one seed at a time;
the batch engine needs one stream per noisy body. Here the hashing runs on arrays of seeds
(numpy's algorithm: SeedSequence of pool size 4, then PCG64's ``srandom``), and one
Generator takes each state in turn: the same streams (test/campaign/test_noise.py).
Why: docs/campaigns.md (The compiled periods).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ['pcg64_states']

# SeedSequence's hash constants (numpy/random/bit_generator.pyx)
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R, _SHIFT, _WORD = 0xCA01F9DD, 0x4973F715, np.uint32(16), 0xFFFFFFFF
#: PCG64's 128-bit multiplier (numpy/random/src/pcg64/pcg64.h).
_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341
_MASK = (1 << 128) - 1
#: Seeds below this fill the pool of 4 words; larger ones take numpy's own path.
_POOL_SEEDS = 1 << 128

_U32 = NDArray[np.uint32]


class _Hash:
    """SeedSequence's running hash constant, applied to arrays of words."""

    def __init__(self, start: int, multiplier: int) -> None:
        self.constant, self.multiplier = start, multiplier

    def __call__(self, value: _U32) -> _U32:
        value = value ^ np.uint32(self.constant)
        self.constant = (self.constant * self.multiplier) & _WORD
        value = value * np.uint32(self.constant)
        mixed: _U32 = value ^ (value >> _SHIFT)
        return mixed


def _mix(x: _U32, y: _U32) -> _U32:
    result = np.uint32(_MIX_L) * x - np.uint32(_MIX_R) * y
    mixed: _U32 = result ^ (result >> _SHIFT)
    return mixed


def _pool_words(seeds: Sequence[int]) -> list[list[int]]:
    """``SeedSequence(seed).generate_state(4, uint64)`` of each seed below 2¹²⁸."""
    words = np.array([[(s >> (32 * i)) & _WORD for i in range(4)] for s in seeds],
                     dtype=np.uint32).reshape(-1, 4).T
    hashmix = _Hash(_INIT_A, _MULT_A)
    pool = [hashmix(words[i]) for i in range(4)]  # zeros beyond a seed's words: the same
    for source in range(4):
        for target in range(4):
            if source != target:
                pool[target] = _mix(pool[target], hashmix(pool[source]))
    output = _Hash(_INIT_B, _MULT_B)
    state = [output(pool[i % 4]).astype(np.uint64) for i in range(8)]
    return [(state[2 * k] | (state[2 * k + 1] << np.uint64(32))).tolist() for k in range(4)]


def pcg64_states(seeds: Sequence[int]) -> list[dict[str, Any]]:
    """``np.random.PCG64(seed).state`` of each seed (an int ≥ 0), in order."""
    small = [s for s in seeds if s < _POOL_SEEDS]
    words = iter(zip(*_pool_words(small), strict=True)) if small else iter(())
    states: list[dict[str, Any]] = []
    for seed in seeds:
        if seed >= _POOL_SEEDS:
            states.append(dict(np.random.PCG64(seed).state))
            continue
        high, low, sequence_high, sequence_low = next(words)
        increment = (((sequence_high << 64) | sequence_low) << 1 | 1) & _MASK
        # srandom: state 0, step, add the seed, step (a step: state·M + inc mod 2¹²⁸)
        state = ((increment + ((high << 64) | low)) * _MULTIPLIER + increment) & _MASK
        states.append({'bit_generator': 'PCG64', 'state': {'state': state, 'inc': increment},
                       'has_uint32': 0, 'uinteger': 0})
    return states
