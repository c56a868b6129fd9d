# Perception evaluation (issue 3): Table I, the randomised sweep and the speed benchmark.
# Results and commands: docs/perception-results.md.
add_executable(perception_eval perception_eval.cpp figures.cpp)
target_link_libraries(perception_eval PRIVATE iwm_soil_surface_core iwm_camera_core iwm_plot)
iwm_target_defaults(perception_eval)

add_executable(perception_bench perception_bench.cpp)
target_link_libraries(perception_bench PRIVATE iwm_soil_surface_core iwm_camera_core
                                               benchmark::benchmark pcl_common pcl_filters
                                               pcl_sample_consensus pcl_segmentation)
target_include_directories(perception_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
iwm_target_defaults(perception_bench)

if(TARGET iwm_camera_adapter AND TARGET iwm_soil_surface)
  # Evaluation 5: capture -> SoilSurface over DDS against a real iwm_soil_surface process
  # (domains 231-232). A 2-second smoke run at 5 Hz is a ctest (every frame must be answered;
  # 5 Hz so that it holds on a loaded CI machine); the 30 Hz runs are in docs/perception-results.md.
  add_executable(perception_dds_bench perception_dds_bench.cpp)
  target_link_libraries(perception_dds_bench PRIVATE iwm_camera_adapter)
  iwm_target_defaults(perception_dds_bench)
  add_test(NAME perception_dds_bench_smoke
           COMMAND perception_dds_bench --soil-surface $<TARGET_FILE:iwm_soil_surface>
                   --config ${PROJECT_SOURCE_DIR}/config/iwm.yaml --seconds 2 --rate 5
                   --domain 231)
  set_tests_properties(perception_dds_bench_smoke PROPERTIES TIMEOUT 60)
endif()

if(TARGET iwm_camera AND TARGET iwm_dds)
  # The camera service's own sustained streaming rate over DDS against a real iwm_camera
  # process (domain 166); the 30 Hz runs are in docs/perception-results.md. Not a ctest: a
  # rate is a measurement for a quiet machine, not a pass/fail on a loaded CI runner.
  add_executable(camera_stream_bench camera_stream_bench.cpp)
  target_link_libraries(camera_stream_bench PRIVATE iwm_dds CLI11::CLI11)
  iwm_target_defaults(camera_stream_bench)
endif()

# Multi-view perception (issue 13): one view against K views on scenes with a canopy from sparse
# to closed. Results and command: docs/BENCHMARKS.md.
add_executable(multiview_eval multiview_eval.cpp)
target_link_libraries(multiview_eval PRIVATE iwm_soil_surface_core iwm_camera_core iwm_arm_core
                                             opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(multiview_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(multiview_eval PRIVATE IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
iwm_target_defaults(multiview_eval)
