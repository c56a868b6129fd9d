add_executable(iwm_arm_test
  kinematics_test.cpp
  controller_test.cpp
  sampler_test.cpp
  params_test.cpp
  views_test.cpp)
target_link_libraries(iwm_arm_test PRIVATE iwm_arm_core GTest::gtest_main)
target_compile_definitions(iwm_arm_test PRIVATE
  IWM_ARM_SECTION_FILE="${PROJECT_SOURCE_DIR}/config/sections/arm.yaml"
  IWM_WORKSTATION_SECTION="${PROJECT_SOURCE_DIR}/config/sections/workstation.yaml")
iwm_target_defaults(iwm_arm_test)
gtest_discover_tests(iwm_arm_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Hand-eye calibration (OpenCV aruco, the simulated ChArUco board).
add_executable(iwm_hand_eye_test hand_eye_test.cpp)
target_link_libraries(iwm_hand_eye_test PRIVATE iwm_arm_calib GTest::gtest_main)
target_compile_definitions(iwm_hand_eye_test PRIVATE
  IWM_WORKSTATION_SECTION="${PROJECT_SOURCE_DIR}/config/sections/workstation.yaml")
iwm_target_defaults(iwm_hand_eye_test)
gtest_discover_tests(iwm_hand_eye_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Adapter over real Fast DDS on loopback (domain 167).
add_executable(iwm_arm_node_test arm_node_test.cpp)
target_link_libraries(iwm_arm_node_test PRIVATE iwm_arm_adapter GTest::gtest_main)
iwm_target_defaults(iwm_arm_node_test)
gtest_discover_tests(iwm_arm_node_test DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

# The command line used for evaluation, and --help with the schema.
add_test(NAME arm.simulate_cli_moist COMMAND iwm_arm simulate --scenario moist --json)
set_tests_properties(arm.simulate_cli_moist PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "\"status\":\"ok\".*\"true_compliance_m_per_n\"")
add_test(NAME arm.simulate_cli_rock COMMAND iwm_arm simulate --scenario rock --seed 2 --json)
set_tests_properties(arm.simulate_cli_rock PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "\"status\":\"rigid_obstacle\"")
# The hand-eye command line as the issue names it: 15 simulated views give an estimate, 2 are
# refused.
add_test(NAME arm.calibrate_hand_eye_cli
         COMMAND iwm_arm calibrate-hand-eye --sim --views 15 --seed 3 --json)
set_tests_properties(arm.calibrate_hand_eye_cli PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "\"method\":\"[A-Z]+\".*\"rotation_error_deg\":0\\.0.*\"status\":\"ok\".*\"transform\":\\[")
add_test(NAME arm.calibrate_hand_eye_degenerate
         COMMAND iwm_arm calibrate-hand-eye --sim --views 2 --json)
set_tests_properties(arm.calibrate_hand_eye_degenerate PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "\"reason\":\"2 usable views: at least 3.*\"status\":\"degenerate\"")
add_test(NAME arm.help COMMAND iwm_arm --help)
set_tests_properties(arm.help PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "arm.safety.force_limit_n")
add_test(NAME arm.bad_config COMMAND iwm_arm --config ${CMAKE_CURRENT_SOURCE_DIR}/bad_arm.yaml
                                     simulate --scenario dry --json)
set_tests_properties(arm.bad_config PROPERTIES LABELS unit WILL_FAIL TRUE)

# The libfranka backend's source against a test double of libfranka's declarations: built and
# run everywhere (no libfranka needed); with libfranka the same source goes into iwm_arm.
add_executable(iwm_franka_backend_test franka_backend_test.cpp franka_double/fake_robot.cpp
                                       ${PROJECT_SOURCE_DIR}/services/arm/src/franka/franka_backend.cpp)
target_include_directories(iwm_franka_backend_test BEFORE PRIVATE
                           ${CMAKE_CURRENT_SOURCE_DIR}/franka_double/include)
target_link_libraries(iwm_franka_backend_test PRIVATE iwm_arm_core GTest::gtest_main)
iwm_target_defaults(iwm_franka_backend_test)
gtest_discover_tests(iwm_franka_backend_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
