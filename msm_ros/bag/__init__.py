"""Bags: MCAP writing as rosbag2 does it, reading, vectorized CDR decoding and analysis.

Pure modules (no rclpy): :mod:`.schema` (ros2msg schema text), :mod:`.qos` (offered QoS
YAML), :mod:`.writer` (chunked, split MCAP files), :mod:`.cdr` (numpy decoding of Imu and
WrenchStamped), :mod:`.reader`, :mod:`.analysis`, :mod:`.plots` and the :mod:`.cli`
``msm_analyze``. The recording node is :mod:`msm_ros.nodes.logger`.
"""
