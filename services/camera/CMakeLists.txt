# iwm_camera_core: simulated D435 renderer, backends, PCD/PLY io and the config view. No DDS.
add_library(iwm_camera_core STATIC
  src/core/sim_renderer.cpp
  src/core/plant_truth.cpp
  src/core/backend.cpp
  src/core/cloud_io.cpp
  src/core/camera_config.cpp)
add_library(iwm::camera_core ALIAS iwm_camera_core)
target_include_directories(iwm_camera_core PUBLIC include)
target_link_libraries(iwm_camera_core PUBLIC iwm_common Eigen3::Eigen)
# PCL only behind cloud_io.cpp.
target_include_directories(iwm_camera_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(iwm_camera_core PRIVATE pcl_common pcl_io)
iwm_target_defaults(iwm_camera_core)

if(TARGET iwm_dds)
  # The DDS adapter (msg <-> domain conversions, readers/writers) as a library for the tests.
  add_library(iwm_camera_adapter STATIC src/adapter/camera_node.cpp src/adapter/convert.cpp
                                        src/adapter/ros2_backend.cpp src/adapter/sim_scene_feed.cpp)
  target_include_directories(iwm_camera_adapter PUBLIC src)
  target_link_libraries(iwm_camera_adapter PUBLIC iwm_camera_core iwm_dds iwm_ros2)
  iwm_target_defaults(iwm_camera_adapter)

  add_executable(iwm_camera src/main.cpp src/render_command.cpp)
  target_link_libraries(iwm_camera PRIVATE iwm_camera_adapter nlohmann_json::nlohmann_json)
  iwm_target_defaults(iwm_camera)
endif()
