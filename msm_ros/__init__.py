"""msm_ros: the metriplectic servo-motor (Materassi & Morrison) on a ROS 2 graph.

The pure core (no rclpy): :mod:`msm_ros.rigid_body` (inertia tensor σ, H, Euler's
equations), :mod:`msm_ros.metriplectic` (the servo torque, eq. tau.servo.L),
:mod:`msm_ros.integrators` (Gauss–Legendre), :mod:`msm_ros.attitude`,
:mod:`msm_ros.plant` and :mod:`msm_ros.summary`; beyond the paper :mod:`msm_ros.canonical`
((χ, p) model), :mod:`msm_ros.stability`, :mod:`msm_ros.sampled_data` (energy-conserving
hold), :mod:`msm_ros.convergence` and :mod:`msm_ros.paper` (``msm_paper``).
ROS shells live in :mod:`msm_ros.nodes`.
"""

__all__ = ['__version__']

__version__ = '0.1.0'
