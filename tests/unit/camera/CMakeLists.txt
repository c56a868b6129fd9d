add_executable(camera_core_test sim_renderer_test.cpp cloud_io_test.cpp camera_config_test.cpp)
target_link_libraries(camera_core_test PRIVATE iwm_camera_core GTest::gtest_main)
target_compile_definitions(camera_core_test PRIVATE IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
iwm_target_defaults(camera_core_test)
gtest_discover_tests(camera_core_test DISCOVERY_TIMEOUT 30)

# The ros2 camera backend over real Fast DDS (domain 219).
if(TARGET iwm_camera_adapter)
  add_executable(iwm_camera_ros2_test ros2_backend_test.cpp)
  target_link_libraries(iwm_camera_ros2_test PRIVATE iwm_camera_adapter GTest::gtest_main)
  iwm_target_defaults(iwm_camera_ros2_test)
  gtest_discover_tests(iwm_camera_ros2_test PROPERTIES LABELS unit RESOURCE_LOCK dds_domain_219
                       ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
endif()
