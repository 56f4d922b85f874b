<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>formation_ros</name>
  <version>0.1.0</version>
  <description>
    Tracking control of multiple mobile robots with inter-robot collision avoidance:
    virtual-robot tracking, l-l control with a terminal attractor, a supervisor for the
    communication range and priority switching, a kinematic sim, MCAP recording and reports.
  </description>
  <maintainer email="formation_ros@example.com">formation_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- from PyPI, no rosdep keys (pip install -r requirements.txt, or setup.py's
       install_requires): mcap, rosbags; optional numba, dask[distributed], foxglove-sdk
       (setup.py's extras engine, live) -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- from PyPI: mcap-ros2-support, quadprog, websockets, ruff -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
