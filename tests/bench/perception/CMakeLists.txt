# Perception evaluation (issue 3): Table I, the randomised sweep and the speed benchmark.
# Results and commands: docs/perception-results.md.
add_executable(perception_eval perception_eval.cpp)
target_link_libraries(perception_eval PRIVATE iwm_soil_surface_core iwm_camera_core)
iwm_target_defaults(perception_eval)

add_executable(perception_bench perception_bench.cpp)
target_link_libraries(perception_bench PRIVATE iwm_soil_surface_core iwm_camera_core
                                               benchmark::benchmark pcl_common pcl_filters
                                               pcl_sample_consensus pcl_segmentation)
target_include_directories(perception_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
iwm_target_defaults(perception_bench)
