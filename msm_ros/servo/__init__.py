"""Sensing and actuation around the law (pure, no rclpy): what the controller does per sample.

:mod:`.input_guard` (sample validation, watchdog), :mod:`.sensor` (mounting, bias, low-pass,
the simulator's gyro model), :mod:`.actuator` (torque limits, the simulator's actuator
model) and :mod:`.diagnostics` (the content of ``/diagnostics``).
"""
