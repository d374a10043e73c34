# The random half of sweep_disturbances.yaml: a white torque of 1 mN·m per axis (drawn each
# 0.1 s period and held) on the paper's body near its minor axis, 3 gains × 3 spins × 4 seeds.
#   msm_sweep config/sweep_disturbances_random.yaml --engine scalar --output out/random
description: random disturbance torque, paper's body near the minor axis
seed: 21
repeats: 4
base:
  duration: 800.0
  inertia: [10.0, 5.0, 1.0]
  disturbance_torque_std: 1.0e-3
grid:
  gain: [-0.03, -0.1, -0.3]
  initial_angular_momentum: [[0.01, 0.01, 0.5], [0.02, 0.02, 1.0], [0.04, 0.04, 2.0]]
