# The paper's scenario (Materassi & Morrison, Figs 1-2): I = (10, 5, 1) kg·m²,
# 2kC' = 0.1 s, L(0) = (1, 0.1, 0.1) N·m·s. Use with --ros-args --params-file msm.yaml.
/**:
  ros__parameters:
    inertia: [10.0, 5.0, 1.0]
/simulator:
  ros__parameters:
    initial_angular_momentum: [1.0, 0.1, 0.1]
    mode: lockstep
    dt: 0.1
    control_period: 0.1
    duration: 1500.0
/msm_controller:
  ros__parameters:
    gain: 0.1
    # the Casimir C(L²) of eq. tau.servo.L: constant 2kC' = gain (the paper's examples), or
    # polynomial / tanh (docs/physics.md §7), e.g. casimir: tanh, gain: 1.0,
    # casimir_reference_momentum: 0.6, casimir_width: 0.1 ends on the polhode |L| = 0.6 N·m·s
    casimir: constant
