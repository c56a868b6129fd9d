# Multi-process tests of the whole graph over real Fast DDS on loopback. Each test has its own
# domain id (docs/testing.md) so they can run beside the unit tests.
add_executable(iwm_visit_test visit_test.cpp)
target_link_libraries(iwm_visit_test PRIVATE iwm_dds SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(iwm_visit_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}")
iwm_target_defaults(iwm_visit_test)
add_test(NAME integration.full_visit COMMAND iwm_visit_test)
set_tests_properties(integration.full_visit PROPERTIES
  LABELS "integration;system" TIMEOUT 400 RUN_SERIAL TRUE
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
