# What the MSM does under disturbance torques (docs/physics.md, "Disturbance torques"): the
# paper's body near its minor axis (negative gains: the minor axis is the target), 3 gains ×
# 3 spins × 3 constant torques (none, transverse, along the spin); the random torque is in
# sweep_disturbances_random.yaml, the orbit's own in sweep_disturbances_orbit.yaml. The
# disturbances need the scalar engine:
#   msm_sweep config/sweep_disturbances.yaml --engine scalar --output out/disturbances
description: steady alignment error and energy pumped in under disturbances, paper's body
seed: 20
repeats: 1
base:
  duration: 800.0
  inertia: [10.0, 5.0, 1.0]
grid:
  disturbance_torque: [[0.0, 0.0, 0.0], [1.0e-3, 0.0, 0.0], [0.0, 0.0, 1.0e-3]]
  gain: [-0.03, -0.1, -0.3]
  initial_angular_momentum: [[0.01, 0.01, 0.5], [0.02, 0.02, 1.0], [0.04, 0.04, 2.0]]
