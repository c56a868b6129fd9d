# DDS Security (docs/security.md), domain 223. The PKI is made fresh at test time into the build
# tree by a fixture (no key is ever committed); the graph then runs with one identity per
# service while outsiders try to read soil data and publish commands.
set(iwm_security_dir "${CMAKE_CURRENT_BINARY_DIR}/pki-root")

add_executable(iwm_security_intruder intruder.cpp)
target_link_libraries(iwm_security_intruder PRIVATE iwm_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_security_intruder)

add_executable(iwm_security_test security_test.cpp)
target_link_libraries(iwm_security_test PRIVATE iwm_dds SQLite::SQLite3 nlohmann_json::nlohmann_json
                      GTest::gtest_main)
target_compile_definitions(iwm_security_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}"
  IWM_SECURITY_DIR="${iwm_security_dir}")
target_include_directories(iwm_security_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/integration")
iwm_target_defaults(iwm_security_test)
add_dependencies(iwm_security_test iwm_security_intruder)

add_test(NAME security.pki COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/setup_pki.sh" "${iwm_security_dir}")
set_tests_properties(security.pki PROPERTIES LABELS security TIMEOUT 120
                     FIXTURES_SETUP iwm_security_pki)
add_test(NAME security.graph COMMAND iwm_security_test)
set_tests_properties(security.graph PROPERTIES
  LABELS security TIMEOUT 520 RUN_SERIAL TRUE FIXTURES_REQUIRED iwm_security_pki
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
