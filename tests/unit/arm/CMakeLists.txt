add_executable(iwm_arm_test
  kinematics_test.cpp
  controller_test.cpp
  sampler_test.cpp
  params_test.cpp)
target_link_libraries(iwm_arm_test PRIVATE iwm_arm_core GTest::gtest_main)
target_compile_definitions(iwm_arm_test PRIVATE
  IWM_ARM_SECTION_FILE="${PROJECT_SOURCE_DIR}/config/sections/arm.yaml")
iwm_target_defaults(iwm_arm_test)
gtest_discover_tests(iwm_arm_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Adapter over real Fast DDS on loopback (domain 167).
add_executable(iwm_arm_node_test arm_node_test.cpp)
target_link_libraries(iwm_arm_node_test PRIVATE iwm_arm_adapter GTest::gtest_main)
iwm_target_defaults(iwm_arm_node_test)
gtest_discover_tests(iwm_arm_node_test DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
