# ROS 2's conventions on the same DDS (docs/interop.md): with enabled, iwm_soil_surface and
# iwm_scheduler also publish the soil surface, the assessments and the container status as
# ROS 2 topics (rt/iwm/..., ROS 2 type names and message layouts) for `ros2 topic echo`, rviz2
# and Foxglove. Off by default: nothing of ROS is needed to build, test or run iwm.
ros2:
  enabled: false
