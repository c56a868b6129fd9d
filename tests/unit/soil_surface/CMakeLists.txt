add_executable(soil_surface_core_test
  stages_test.cpp
  pipeline_test.cpp)
target_link_libraries(soil_surface_core_test PRIVATE iwm_soil_surface_core iwm_camera_core
                                                     GTest::gtest_main)

# The visit's occupancy map and the multi-view perception (OctoMap read back in the test).
add_executable(soil_surface_multiview_test multiview_test.cpp)
target_link_libraries(soil_surface_multiview_test PRIVATE iwm_soil_surface_core iwm_camera_core
                                                          octomap octomath GTest::gtest_main)
target_compile_definitions(soil_surface_multiview_test PRIVATE IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
iwm_target_defaults(soil_surface_multiview_test)
gtest_discover_tests(soil_surface_multiview_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
target_compile_definitions(soil_surface_core_test PRIVATE IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
iwm_target_defaults(soil_surface_core_test)
gtest_discover_tests(soil_surface_core_test DISCOVERY_TIMEOUT 30)

if(TARGET iwm_soil_surface_adapter AND TARGET iwm_camera_adapter)
  # Both perception nodes over real Fast DDS on loopback, domain 162.
  add_executable(perception_nodes_test perception_nodes_test.cpp)
  target_link_libraries(perception_nodes_test PRIVATE iwm_soil_surface_adapter iwm_camera_adapter
                                                      GTest::gtest_main)
  iwm_target_defaults(perception_nodes_test)
  gtest_discover_tests(perception_nodes_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)
endif()

if(TARGET iwm_soil_surface AND TARGET iwm_camera)
  add_test(NAME soil_surface_cli_json
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:iwm_soil_surface>
                   -DCAMERA=$<TARGET_FILE:iwm_camera> -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_json_test.cmake)
endif()
