"""Physics of the paper (pure, no rclpy): the rigid body, the metriplectic torque, integrators.

:mod:`.rigid_body` (inertia tensor σ, H, Euler's equations), :mod:`.metriplectic` (the
servo torque of eq. tau.servo.L), :mod:`.integrators` (Gauss–Legendre), :mod:`.attitude`,
:mod:`.plant` (the simulated body) and :mod:`.summary`; beyond the paper :mod:`.canonical`
((χ, p) model, eq022), :mod:`.stability`, :mod:`.sampled_data` (energy-conserving hold) and
:mod:`.convergence`.
"""
