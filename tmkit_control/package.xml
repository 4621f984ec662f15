<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tmkit_control</name>
  <version>0.1.0</version>
  <description>The control node: a 1 kHz trajectory-tracking loop with a QP correction layer, serving plan execution and FollowJointTrajectory.</description>
  <maintainer email="maintainers@tmkit.dev">TMKit maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tmkit_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tmkit_scene</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
