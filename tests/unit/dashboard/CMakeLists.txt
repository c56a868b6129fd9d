add_executable(iwm_dashboard_test server_test.cpp history_test.cpp)
target_link_libraries(iwm_dashboard_test PRIVATE iwm_dashboard_core iwm_scheduler_core
                                                 PkgConfig::HTTPLIB GTest::gtest_main)
target_include_directories(iwm_dashboard_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/unit")
target_compile_definitions(iwm_dashboard_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_dashboard_test)
gtest_discover_tests(iwm_dashboard_test PROPERTIES LABELS unit)
