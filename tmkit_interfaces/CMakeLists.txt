cmake_minimum_required(VERSION 3.8)
project(tmkit_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Geometry.msg"
  "msg/Frame.msg"
  "msg/AllowedCollision.msg"
  "msg/SceneGraph.msg"
  "msg/ReparentEvent.msg"
  "msg/PlanSegment.msg"
  "msg/PlanStep.msg"
  "msg/TaskMotionPlan.msg"
  "msg/PlanStatistics.msg"
  "msg/ControllerState.msg"
  "msg/LoopStatistics.msg"
  "msg/SimulationStatus.msg"
  "srv/GetScene.srv"
  "srv/ApplyReparent.srv"
  "srv/ChangeContacts.srv"
  "srv/ResetScene.srv"
  "srv/StepSimulation.srv"
  "srv/RenderImage.srv"
  "action/Plan.action"
  "action/Execute.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
