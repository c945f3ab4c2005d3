<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whole_body_control</name>
  <version>0.2.0</version>
  <description>
    Whole-body control of a nonholonomic mobile manipulator (differential-drive base and a DH arm)
    with dual-quaternion feedback linearization and the classic linear dual-quaternion law;
    kinematic robot, goal publisher, MCAP recorder and launch-free experiments.
  </description>
  <maintainer email="maintainers@whole-body-control.invalid">whole_body_control maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS: rclpy and the message packages the nodes import (tf2_msgs is optional: /tf is
       published where it imports). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- Python libraries with rosdep keys. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- pip only (no rosdep key): ruckig (planned references), daqp (controller.solver: qp),
       rosbags and mcap (bags).
       setup.py's install_requires names them, so `pip install .` or rosdep's pip keys
       bring them; dask and distributed (study/tune --scheduler) are optional:
       pip install .[cluster]. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
