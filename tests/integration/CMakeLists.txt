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

add_executable(iwm_restart_test restart_test.cpp)
target_link_libraries(iwm_restart_test PRIVATE SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(iwm_restart_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}")
iwm_target_defaults(iwm_restart_test)
add_test(NAME integration.scheduler_restart COMMAND iwm_restart_test)
set_tests_properties(integration.scheduler_restart PROPERTIES
  LABELS "integration;fault" TIMEOUT 480 RUN_SERIAL TRUE
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

add_executable(iwm_disk_full_test disk_full_test.cpp)
target_link_libraries(iwm_disk_full_test PRIVATE SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(iwm_disk_full_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}")
iwm_target_defaults(iwm_disk_full_test)
add_test(NAME integration.database_full COMMAND iwm_disk_full_test)
set_tests_properties(integration.database_full PROPERTIES
  LABELS "integration;fault" TIMEOUT 480 RUN_SERIAL TRUE
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

# The serial probe end to end: `iwm_probe read` on a socat pseudo-terminal, then the service
# refusing to start without its device (tests/unit/probe/serial_test.cpp has the faults).
add_test(NAME device.probe_serial
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/probe_serial_cli_test.sh" $<TARGET_FILE:iwm_probe>
                 "${PROJECT_SOURCE_DIR}/tests/unit/probe/data/serial_session.txt")
set_tests_properties(device.probe_serial PROPERTIES LABELS "integration;device" TIMEOUT 60
                     SKIP_RETURN_CODE 77)

# Every executable answers --help with its configuration schema, and refuses a malformed
# config naming the key, before it creates any DDS entity. The bad file has one wrong value in
# each service's own section.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/bad_config.yaml"
     "sim:\n  speedup: fast\nugv:\n  capacity: x\ncamera:\n  noise:\n    baseline_m: abc\n"
     "soil_surface:\n  plane:\n    max_tilt_deg: abc\narm:\n  control_rate_hz: abc\n"
     "probe:\n  adc:\n    bits: abc\nscheduler:\n  eto_mm_per_day: abc\n"
     "dashboard:\n  rate_per_s: abc\n")
foreach(svc sim camera soil_surface arm probe ugv scheduler dashboard)
  add_test(NAME cli.help.${svc} COMMAND iwm_${svc} --help)
  set_tests_properties(cli.help.${svc} PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "--config.*--domain.*Configuration \\(section")
  add_test(NAME cli.bad_config.${svc}
           COMMAND iwm_${svc} --domain 199 --config "${CMAKE_CURRENT_BINARY_DIR}/bad_config.yaml")
  set_tests_properties(cli.bad_config.${svc} PROPERTIES LABELS unit TIMEOUT 20
                       PASS_REGULAR_EXPRESSION "key '${svc}\\.[a-z_.]+': expected a")
endforeach()
