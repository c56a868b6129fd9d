add_executable(iwm_scheduler_test visit_test.cpp resume_test.cpp water_balance_test.cpp store_test.cpp planner_test.cpp
                                  assessment_history_test.cpp
                                  season_test.cpp calibration_test.cpp truth_score_test.cpp
                                  container_filter_test.cpp eto_test.cpp
                                  climate_record_test.cpp operator_test.cpp
                                  ugv_fleet_test.cpp visit_queue_test.cpp)
target_link_libraries(iwm_scheduler_test PRIVATE iwm_scheduler_core iwm_season iwm_calibration
                                                 nlohmann_json::nlohmann_json
                                                 GTest::gtest_main)
target_include_directories(iwm_scheduler_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/unit")
target_compile_definitions(iwm_scheduler_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_scheduler_test)
gtest_discover_tests(iwm_scheduler_test PROPERTIES LABELS unit
                     ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

# `iwm_scheduler eto` as a user calls it: FAO-56 Example 18 (Brussels, daily: 3.88 mm/day) and
# Example 19 (N'Diaye, 14-15 h: 0.63 mm/h), and an input out of range refused with exit 2.
if(TARGET iwm_scheduler)
  add_test(NAME scheduler.eto_cli_daily
           COMMAND iwm_scheduler eto --tmax 21.5 --tmin 12.3 --rh-max 84 --rh-min 63
                   --sunshine-hours 9.25 --wind 2.778 --wind-height 10 --altitude 100
                   --latitude 50.8 --day-of-year 187 --json)
  set_tests_properties(scheduler.eto_cli_daily PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "\"eto_mm_per_day\":3\\.8[78]")
  add_test(NAME scheduler.eto_cli_hourly
           COMMAND iwm_scheduler eto --hourly --t 38 --rh 52 --rs 2.45 --wind 3.3 --altitude 8
                   --latitude 16.2167 --longitude -16.25 --utc-offset -1 --day-of-year 274
                   --hour 14.5 --json)
  set_tests_properties(scheduler.eto_cli_hourly PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "\"eto_mm_per_hour\":0\\.6[23]")
  add_test(NAME scheduler.eto_cli_refuses
           COMMAND sh -c "$<TARGET_FILE:iwm_scheduler> eto --tmax 21 --tmin 12 --rh-max 84 --rh-min 63 --sunshine-hours 17 --latitude 50.8 --day-of-year 187 --json 2>&1; test $? -eq 2 && echo exit-2")
  set_tests_properties(scheduler.eto_cli_refuses PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "error: --sunshine-hours 17: sunshine must be in \\[0, N\\] where N = 16\\.1 h.*exit-2")
endif()
