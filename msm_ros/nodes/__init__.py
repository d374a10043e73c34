"""ROS 2 shells over the pure core: they convert messages, call the core and publish."""
