"""formation_ros: tracking control of multiple mobile robots with inter-robot collision
avoidance (VR tracking, l-l control with a terminal attractor), for ROS 2 Jazzy."""

__version__ = '0.1.0'
