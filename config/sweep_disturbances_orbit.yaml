# The orbit's own disturbances on the paper's body near its minor axis, ISS-like TLE orbit in
# IGRF-14: the gravity gradient, and a residual dipole of 0.1 A·m² per axis, 3 gains × 3 spins.
#   msm_sweep config/sweep_disturbances_orbit.yaml --engine scalar --output out/orbit
description: gravity gradient and residual dipole on an ISS-like orbit, paper's body
seed: 22
base:
  duration: 800.0
  inertia: [10.0, 5.0, 1.0]
  orbit: tle
  tle: ['1 25544U 98067A   25001.50000000  .00016717  00000-0  10270-3 0  9000',
        '2 25544  51.6400 208.9163 0006317  69.9862  25.2906 15.49815350123454']
  field_model: igrf
grid:
  gravity_gradient: [true, false]
  residual_dipole: [[0.0, 0.0, 0.0], [0.1, 0.1, 0.1]]
  gain: [-0.03, -0.1, -0.3]
  initial_angular_momentum: [[0.01, 0.01, 0.5], [0.02, 0.02, 1.0], [0.04, 0.04, 2.0]]
