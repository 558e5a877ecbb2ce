# ROS 2 interface package of Curb. Drop idl/curb_msgs into a colcon workspace and build it as
# is (`colcon build --packages-select curb_msgs`); the types then talk to curbd directly.
# Curb's own build does not use this file: idl/CMakeLists.txt generates the DDS types from the
# same .msg/.srv files.
cmake_minimum_required(VERSION 3.8)
project(curb_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Point2.msg"
  "msg/TrajectoryPoint.msg"
  "msg/Trajectory.msg"
  "msg/ObjectState.msg"
  "msg/LaneMarking.msg"
  "msg/RoadGeometry.msg"
  "msg/Scene.msg"
  "msg/MaskSlice.msg"
  "msg/DrivableArea.msg"
  "msg/Status.msg"
  "msg/Verdict.msg"
  "msg/Health.msg"
  "srv/CheckTrajectories.srv"
  "srv/GetDrivableArea.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
