add_executable(iwm_common_test config_test.cpp greenhouse_test.cpp workstation_test.cpp
  ledger_test.cpp clock_test.cpp)
target_link_libraries(iwm_common_test PRIVATE iwm_common SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(iwm_common_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_common_test)
gtest_discover_tests(iwm_common_test PROPERTIES LABELS unit)

add_executable(iwm_dds_test dds_test.cpp)
target_link_libraries(iwm_dds_test PRIVATE iwm_dds GTest::gtest_main)
iwm_target_defaults(iwm_dds_test)
gtest_discover_tests(iwm_dds_test PROPERTIES LABELS unit ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

# The ROS 2 mirror (domain 218) and the ROS 2 messages against their definitions.
add_executable(iwm_ros2_test ros2_test.cpp)
target_link_libraries(iwm_ros2_test PRIVATE iwm_ros2 GTest::gtest_main)
iwm_target_defaults(iwm_ros2_test)
gtest_discover_tests(iwm_ros2_test PROPERTIES LABELS unit RESOURCE_LOCK dds_domain_218
                     ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME ros2.msgs_match_idl
           COMMAND ${Python3_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/ros2_msgs_check.py"
                   "${PROJECT_SOURCE_DIR}")
  set_tests_properties(ros2.msgs_match_idl PROPERTIES LABELS unit)
endif()

# iwm/health and its watchdog (domains 156-158); its own process: the watchdog test requests
# the process-wide shutdown.
add_executable(iwm_health_test health_test.cpp)
target_link_libraries(iwm_health_test PRIVATE iwm_dds GTest::gtest_main)
iwm_target_defaults(iwm_health_test)
gtest_discover_tests(iwm_health_test PROPERTIES LABELS unit ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

# The PNG plots of reports and benchmarks: round ticks, legends.
add_executable(iwm_plot_test plot_test.cpp)
target_link_libraries(iwm_plot_test PRIVATE iwm_plot GTest::gtest_main)
iwm_target_defaults(iwm_plot_test)
gtest_discover_tests(iwm_plot_test PROPERTIES LABELS unit)
