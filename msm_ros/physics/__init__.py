# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Physics of the paper (pure, no rclpy): the rigid body, the metriplectic torque, integrators.

:mod:`.rigid_body` (inertia tensor σ, H, Euler's equations), :mod:`.metriplectic` (the
servo torque of eq. tau.servo.L), :mod:`.integrators` (Gauss–Legendre), :mod:`.attitude`,
:mod:`.plant` (the simulated body) and :mod:`.summary`; beyond the paper :mod:`.canonical`
((χ, p) model, eq022), :mod:`.stability`, :mod:`.sampled_data` (energy-conserving hold) and
:mod:`.convergence`.

**One argument convention** for every function here: the state or data first (ω, L, τ, a
series of them; for a function of an equilibrium or an orbit, its |L| or rate Ω), then the
model — a :class:`~.metriplectic.MetriplecticLaw` wherever the gain matters, else the
:class:`~.rigid_body.InertiaTensor` — then the other required quantities (an axis, a
period), and options keyword-only. Axis arguments are indices into the ascending
``principal_moments``; what users read names them as the paper does, L(1) (major), L(2),
L(3) (minor) with their moments (:meth:`~.rigid_body.InertiaTensor.principal_axis`).
"""
