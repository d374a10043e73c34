# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Eigenvalues at L(1), L(2), L(3) (|L| = 1 N·m·s) and on the canonical orbit, vs eq023.

Usage: ``python benchmarks/stability_table.py``; prints Markdown tables.
"""

from __future__ import annotations

import numpy as np

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.stability import (
    eq023_matrix,
    is_stable,
    linear_decay_rate,
    orbit_jacobian,
    orbit_transverse_block,
    transverse_eigenvalues,
)
from msm_ros.physics.rigid_body import InertiaTensor


def _complex(values) -> str:
    return ', '.join(f'{v.real:+.5f}{v.imag:+.5f}i' for v in values)


def main() -> None:
    sigma = InertiaTensor.from_values([10.0, 5.0, 1.0])
    print("| 2kC' | axis | transverse eigenvalues 1/s | stable | r = −tr J⊥ 1/s |")
    print('|---|---|---|---|---|')
    for gain in (0.1, -0.1):
        law = MetriplecticLaw(sigma, gain)
        for axis in sigma.paper_axes:
            k = axis.index
            print(f'| {gain:+g} | {axis.label} | '
                  f'{_complex(transverse_eigenvalues(1.0, law, k))} | '
                  f'{is_stable(1.0, law, k)} | {linear_decay_rate(1.0, law, k):+.5f} |')
    print('\nOrbit χ* = (π/2, Ωt, 0), Ω = 0.3 rad/s: (δχ₁, δχ₃, δp₁, δp₃) eigenvalues\n')
    print("| I | 2kC' | derived Δp | printed eq023 |")
    print('|---|---|---|---|')
    for moments in ((5.0, 10.0, 1.0), (10.0, 1.0, 5.0), (10.0, 5.0, 1.0)):
        for gain in (0.1, -0.1):
            law = MetriplecticLaw(InertiaTensor.from_values(moments), gain)
            block = orbit_transverse_block(orbit_jacobian(0.3, law))
            paper = eq023_matrix(np.array(moments), gain / 2.0, 0.3)
            print(f'| {moments} | {gain:+g} | {_complex(np.linalg.eigvals(block))} | '
                  f'{_complex(np.linalg.eigvals(paper))} |')


if __name__ == '__main__':
    main()
