<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tmkit_bag</name>
  <version>0.1.0</version>
  <description>Recording every topic of the graph to MCAP, and replaying MCAP files onto DDS.</description>
  <maintainer email="maintainers@tmkit.dev">TMKit maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tmkit_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
