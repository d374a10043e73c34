# A tiny campaign (tests, a first try): 2 gains × 2 control periods × 2 noise levels × 2 L(0)
# draws of the paper's body, 60 s each: 16 runs in a few seconds with either engine.
#   msm_sweep config/sweep_tiny.yaml --output out/tiny
description: tiny campaign on the paper's body (I = 10, 5, 1 kg·m²)
seed: 7
samples: 2
base:
  duration: 60.0
  inertia: [10.0, 5.0, 1.0]
grid:
  gain: [0.5, 1.0]
  control_period: [0.1, 0.5]
  gyro_noise_std: [0.0, 1.0e-3]
random:
  initial_angular_momentum: {uniform: [[0.9, 0.05, 0.05], [1.0, 0.15, 0.15]]}
