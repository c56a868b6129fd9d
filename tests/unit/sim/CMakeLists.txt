add_executable(iwm_sim_test world_test.cpp climate_test.cpp)
target_link_libraries(iwm_sim_test PRIVATE iwm_sim_core GTest::gtest_main)
target_compile_definitions(iwm_sim_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_sim_test)
gtest_discover_tests(iwm_sim_test PROPERTIES LABELS unit)

# The sim and ugv adapters together over real Fast DDS on loopback (domain 181).
add_executable(iwm_sim_ugv_dds_test sim_ugv_dds_test.cpp)
target_link_libraries(iwm_sim_ugv_dds_test PRIVATE iwm_sim_adapter iwm_ugv_adapter
                                                   GTest::gtest_main)
target_compile_definitions(iwm_sim_ugv_dds_test PRIVATE IWM_TEST_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_sim_ugv_dds_test)
gtest_discover_tests(iwm_sim_ugv_dds_test PROPERTIES LABELS unit
                     ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")
