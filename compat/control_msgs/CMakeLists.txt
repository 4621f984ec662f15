cmake_minimum_required(VERSION 3.8)
project(control_msgs)

# Build only where the environment lacks control_msgs (ROS 2 from PyPI wheels). On a full
# ROS 2 install the real package is registered in another prefix of AMENT_PREFIX_PATH and
# is used instead. (find_package cannot be used for this test: it would also find, and
# load, this package's own previous install.)
string(REPLACE ":" ";" _tmkit_prefixes "$ENV{AMENT_PREFIX_PATH}")
foreach(_tmkit_prefix IN LISTS _tmkit_prefixes)
  if(NOT _tmkit_prefix STREQUAL CMAKE_INSTALL_PREFIX AND
     EXISTS "${_tmkit_prefix}/share/ament_index/resource_index/packages/control_msgs")
    message(STATUS "control_msgs is provided by ${_tmkit_prefix}; not building the stand-in")
    return()
  endif()
endforeach()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointTolerance.msg"
  "msg/JointComponentTolerance.msg"
  "action/FollowJointTrajectory.action"
  DEPENDENCIES builtin_interfaces std_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
