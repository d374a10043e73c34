# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The free rigid body (pure, no rclpy): inertia tensor σ, Euler's equations, integrators.

State first, then the model (the :class:`~.rigid_body.InertiaTensor`), options keyword-only;
axis indices count the ascending principal moments. Derivations: docs/physics.md.
"""
