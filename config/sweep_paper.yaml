# The worked campaign (docs/campaigns.md): choosing the gain 2kC' and the control period for
# the paper's body, I = (10, 5, 1) kg·m², spinning near its major axis, with a gyro of
# growing noise. 6 gains × 5 control periods × 4 noise levels × 4 draws of L(0) = 480 runs
# of 1500 s (5.5 million body-steps).
#   msm_sweep config/sweep_paper.yaml --output output/sweep/paper
description: gain × control period × gyro noise for the paper's body, L(0) near L(1)
seed: 2026
samples: 4
base:
  duration: 1500.0
  dt: 0.1
  inertia: [10.0, 5.0, 1.0]
grid:
  gain: {logspace: [0.03, 1.0, 6]}
  control_period: [0.05, 0.1, 0.2, 0.5, 1.0]
  gyro_noise_std: [0.0, 1.0e-4, 1.0e-3, 1.0e-2]
random:
  # |L(0)| ≈ 1 N·m·s, 6°–25° off the major axis
  initial_angular_momentum: {uniform: [[0.9, -0.3, -0.3], [1.0, 0.3, 0.3]]}
