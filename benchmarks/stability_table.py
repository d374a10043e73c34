"""Eigenvalues at L(1), L(2), L(3) (|L| = 1 N·m·s) and on the canonical orbit, vs eq023.

Usage: ``python benchmarks/stability_table.py``; prints Markdown tables.
"""

from __future__ import annotations

import numpy as np

from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.physics.stability import (eq023_matrix, is_stable, linear_decay_rate, orbit_jacobian,
                               orbit_transverse_block, transverse_eigenvalues)


def _complex(values) -> str:
    return ', '.join(f'{v.real:+.5f}{v.imag:+.5f}i' for v in values)


def main() -> None:
    sigma = InertiaTensor.from_values([10.0, 5.0, 1.0])
    print("| 2kC' | axis (moment) | transverse eigenvalues 1/s | stable | r = −tr J⊥ 1/s |")
    print('|---|---|---|---|---|')
    for gain in (0.1, -0.1):
        for axis in (2, 1, 0):
            print(f'| {gain:+g} | {axis} (I = {sigma.principal_moments[axis]:g}) | '
                  f'{_complex(transverse_eigenvalues(sigma, gain, axis, 1.0))} | '
                  f'{is_stable(sigma, gain, axis, 1.0)} | '
                  f'{linear_decay_rate(sigma, gain, axis, 1.0):+.5f} |')
    print('\nOrbit χ* = (π/2, Ωt, 0), Ω = 0.3 rad/s: (δχ₁, δχ₃, δp₁, δp₃) eigenvalues\n')
    print("| I | 2kC' | derived Δp | printed eq023 |")
    print('|---|---|---|---|')
    for moments in ((5.0, 10.0, 1.0), (10.0, 1.0, 5.0), (10.0, 5.0, 1.0)):
        for gain in (0.1, -0.1):
            block = orbit_transverse_block(orbit_jacobian(InertiaTensor.from_values(moments),
                                                          gain, 0.3))
            paper = eq023_matrix(np.array(moments), gain / 2.0, 0.3)
            print(f'| {moments} | {gain:+g} | {_complex(np.linalg.eigvals(block))} | '
                  f'{_complex(np.linalg.eigvals(paper))} |')


if __name__ == '__main__':
    main()
