add_executable(iwm_scheduler_test visit_test.cpp resume_test.cpp water_balance_test.cpp store_test.cpp planner_test.cpp
                                  assessment_history_test.cpp
                                  season_test.cpp calibration_test.cpp truth_score_test.cpp
                                  container_filter_test.cpp)
target_link_libraries(iwm_scheduler_test PRIVATE iwm_scheduler_core iwm_season iwm_calibration
                                                 nlohmann_json::nlohmann_json
                                                 GTest::gtest_main)
target_include_directories(iwm_scheduler_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/unit")
target_compile_definitions(iwm_scheduler_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_scheduler_test)
gtest_discover_tests(iwm_scheduler_test PROPERTIES LABELS unit
                     ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
