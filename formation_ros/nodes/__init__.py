"""ROS 2 nodes: thin adapters between messages and formation_ros.core."""
