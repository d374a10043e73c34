# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The vectorized seeding against numpy's own: the same PCG64 states, the same streams."""

from __future__ import annotations

import numpy as np

from msm_ros.campaign.noise import pcg64_states

#: Word boundaries of SeedSequence's entropy (32-bit words, a pool of 4) and beyond it.
SEEDS = [0, 1, 7, 2**31, 2**32 - 1, 2**32, 2**32 + 5, 2**64 - 1, 2**64, 2**96 + 3,
         2**128 - 1, 2**128, 2**200 + 11, *range(100, 400)]


def test_each_seed_gets_the_state_default_rng_starts_from():
    states = pcg64_states(SEEDS)
    assert [np.random.PCG64(seed).state for seed in SEEDS] == states


def test_one_generator_taking_each_state_draws_each_seeds_stream():
    generator = np.random.Generator(np.random.PCG64(0))
    for seed, state in zip(SEEDS[:20], pcg64_states(SEEDS[:20]), strict=True):
        generator.bit_generator.state = state
        drawn = generator.standard_normal(6)
        assert drawn.tolist() == np.random.default_rng(seed).standard_normal(6).tolist()


def test_no_seeds_give_no_states():
    assert pcg64_states([]) == []
