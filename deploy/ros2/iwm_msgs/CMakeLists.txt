# The ROS 2 package of iwm's messages: build it in a colcon workspace (colcon build
# --packages-select iwm_msgs) so that ros2 topic echo, rviz2 and Foxglove decode what iwm
# publishes with ros2.enabled. iwm itself never builds this (no ROS needed); its layout is
# idl/ros2/iwm_msgs.idl, checked field by field by tests/unit/common/ros2_msgs_check.py.
cmake_minimum_required(VERSION 3.8)
project(iwm_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SoilSurface.msg"
  "msg/ModalityEstimate.msg"
  "msg/SoilAssessment.msg"
  "msg/ContainerStatus.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
