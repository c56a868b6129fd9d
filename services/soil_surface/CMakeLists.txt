# iwm_soil_surface_core: the soil-surface pipeline (crop, octree, bins, RANSAC, estimators,
# target, appearance), the multi-view occupancy map (OctoMap, occupancy.cpp only) and its config
# view. No DDS. PCL in octree_filter.cpp and plane_fitter.cpp only.
add_library(iwm_soil_surface_core STATIC
  src/core/types.cpp
  src/core/crop_filter.cpp
  src/core/octree_filter.cpp
  src/core/bin_segmentation.cpp
  src/core/plane_fitter.cpp
  src/core/estimators.cpp
  src/core/appearance.cpp
  src/core/pipeline.cpp
  src/core/occupancy.cpp
  src/core/multiview.cpp
  src/core/soil_surface_config.cpp
  src/core/detection_json.cpp)
add_library(iwm::soil_surface_core ALIAS iwm_soil_surface_core)
target_include_directories(iwm_soil_surface_core PUBLIC include)
target_link_libraries(iwm_soil_surface_core
  PUBLIC iwm_common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE pcl_common pcl_octree pcl_sample_consensus pcl_segmentation opencv_core opencv_imgproc
          octomap octomath)
target_include_directories(iwm_soil_surface_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS}
                                                               ${OpenCV_INCLUDE_DIRS})
iwm_target_defaults(iwm_soil_surface_core)

if(TARGET iwm_dds)
  add_library(iwm_soil_surface_adapter STATIC src/adapter/soil_surface_node.cpp
                                              src/adapter/convert.cpp)
  target_include_directories(iwm_soil_surface_adapter PUBLIC src)
  target_link_libraries(iwm_soil_surface_adapter PUBLIC iwm_soil_surface_core iwm_dds iwm_ros2)
  iwm_target_defaults(iwm_soil_surface_adapter)

  add_executable(iwm_soil_surface src/main.cpp src/detect_command.cpp)
  target_link_libraries(iwm_soil_surface PRIVATE iwm_soil_surface_adapter iwm_camera_core)
  iwm_target_defaults(iwm_soil_surface)
endif()
