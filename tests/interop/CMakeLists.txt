# Other DDS vendors (docs/interop.md), domains 215-222: a Cyclone DDS subscriber typed by idlc
# from the same idl/ files at build time (nothing generated is committed) receives the soil
# data of a running Fast DDS graph.
find_package(CycloneDDS REQUIRED)
find_program(IWM_IDLC idlc REQUIRED)

set(cyclone_gen "${CMAKE_CURRENT_BINARY_DIR}/cyclone")
set(cyclone_idl common soil greenhouse)
set(cyclone_sources)
set(cyclone_outputs)
set(cyclone_inputs)
foreach(name IN LISTS cyclone_idl)
  list(APPEND cyclone_sources "${cyclone_gen}/${name}.c")
  list(APPEND cyclone_outputs "${cyclone_gen}/${name}.c" "${cyclone_gen}/${name}.h")
  list(APPEND cyclone_inputs "${PROJECT_SOURCE_DIR}/idl/${name}.idl")
endforeach()
# -t: no type information in discovery. Fast DDS 2.9.1 runs without type objects here
# (idl/CMakeLists.txt) and crashes on received ones; the types match by name and layout.
set(idlc_cmds)
foreach(name IN LISTS cyclone_idl)
  list(APPEND idlc_cmds COMMAND ${IWM_IDLC} -t -Wno-implicit-extensibility
       -I "${PROJECT_SOURCE_DIR}/idl" -o "${cyclone_gen}" "${PROJECT_SOURCE_DIR}/idl/${name}.idl")
endforeach()
add_custom_command(
  OUTPUT ${cyclone_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${cyclone_gen}"
  ${idlc_cmds}
  DEPENDS ${cyclone_inputs}
  COMMENT "idlc: generating Cyclone DDS C types for ${cyclone_idl}"
  VERBATIM)

# The ROS 2 messages of the ros2 mirror (idl/ros2), as rmw_cyclonedds would type them.
set(cyclone_ros2_idl builtin_interfaces std_msgs geometry_msgs iwm_msgs)
set(cyclone_ros2_outputs)
set(cyclone_ros2_inputs)
set(idlc_ros2_cmds)
foreach(name IN LISTS cyclone_ros2_idl)
  list(APPEND cyclone_sources "${cyclone_gen}/${name}.c")
  list(APPEND cyclone_ros2_outputs "${cyclone_gen}/${name}.c" "${cyclone_gen}/${name}.h")
  list(APPEND cyclone_ros2_inputs "${PROJECT_SOURCE_DIR}/idl/ros2/${name}.idl")
  list(APPEND idlc_ros2_cmds COMMAND ${IWM_IDLC} -t -Wno-implicit-extensibility
       -I "${PROJECT_SOURCE_DIR}/idl/ros2" -o "${cyclone_gen}" "${PROJECT_SOURCE_DIR}/idl/ros2/${name}.idl")
endforeach()
add_custom_command(
  OUTPUT ${cyclone_ros2_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${cyclone_gen}"
  ${idlc_ros2_cmds}
  DEPENDS ${cyclone_ros2_inputs}
  COMMENT "idlc: generating Cyclone DDS C types for the ROS 2 messages"
  VERBATIM)

add_executable(iwm_cyclone_echo cyclone_echo.c ${cyclone_sources})
target_include_directories(iwm_cyclone_echo PRIVATE "${cyclone_gen}")
target_link_libraries(iwm_cyclone_echo PRIVATE CycloneDDS::ddsc m)
set_target_properties(iwm_cyclone_echo PROPERTIES C_STANDARD 11)
target_compile_options(iwm_cyclone_echo PRIVATE -Wall -Wextra)

add_executable(iwm_interop_test interop_test.cpp)
target_link_libraries(iwm_interop_test PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json
                      GTest::gtest_main)
target_include_directories(iwm_interop_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/security")
target_compile_definitions(iwm_interop_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}"
  IWM_CYCLONE_ECHO="$<TARGET_FILE:iwm_cyclone_echo>"
  IWM_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
iwm_target_defaults(iwm_interop_test)
add_dependencies(iwm_interop_test iwm_cyclone_echo)

add_test(NAME interop.cyclone_subscriber COMMAND iwm_interop_test)
set_tests_properties(interop.cyclone_subscriber PROPERTIES
  LABELS interop TIMEOUT 400 RUN_SERIAL TRUE
  ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR};CYCLONEDDS_URI=file://${CMAKE_CURRENT_SOURCE_DIR}/cyclone-loopback.xml")
