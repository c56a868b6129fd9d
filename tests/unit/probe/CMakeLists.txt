add_executable(iwm_probe_test probe_model_test.cpp assessment_test.cpp history_test.cpp refit_test.cpp
                              serial_test.cpp)
target_link_libraries(iwm_probe_test PRIVATE iwm_probe_core iwm_assessment nlohmann_json::nlohmann_json SQLite::SQLite3
                                             GTest::gtest_main)
target_compile_definitions(iwm_probe_test PRIVATE
  IWM_PROBE_SECTION="${PROJECT_SOURCE_DIR}/config/sections/probe.yaml"
  IWM_SERIAL_SESSION="${CMAKE_CURRENT_SOURCE_DIR}/data/serial_session.txt")
target_include_directories(iwm_probe_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/unit")
iwm_target_defaults(iwm_probe_test)
gtest_discover_tests(iwm_probe_test PROPERTIES LABELS unit)

# The assessment benchmark lives in tests/bench/assessment; build it from here until
# tests/bench has a CMakeLists of its own (its CMakeLists guards against a second inclusion).
if(IWM_BUILD_BENCH AND NOT EXISTS "${PROJECT_SOURCE_DIR}/tests/bench/CMakeLists.txt")
  add_subdirectory("${PROJECT_SOURCE_DIR}/tests/bench/assessment"
                   "${PROJECT_BINARY_DIR}/tests/bench/assessment")
endif()

add_executable(iwm_probe_node_test probe_node_test.cpp)
target_link_libraries(iwm_probe_node_test PRIVATE iwm_probe_adapter GTest::gtest_main)
target_include_directories(iwm_probe_node_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/unit")
iwm_target_defaults(iwm_probe_node_test)
# Its tests share DDS domain 164: under ctest -j one test's reader sees the other's readings.
gtest_discover_tests(iwm_probe_node_test PROPERTIES LABELS unit RESOURCE_LOCK dds_domain_164
                     ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
