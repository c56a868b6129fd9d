# Runs fastddsgen on every IDL file at build time into the build tree and exposes the result as
# one library, iwm_idl. Nothing generated is committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(IWM_IDL_FILES common camera arm soil greenhouse)
set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${gen_dir}/iwm/msg")

# -cs: IDL is case-insensitive by default, which rejects a member `header` of type `Header`.
# No -typeobject, although this fastddsgen (2.3.0) supports it: its generated constructors
# re-register every TypeObject on each construction of any message, without a guard, so two
# threads constructing samples race inside TypeObjectFactory (seen: iwm_soil_surface crashing
# at start-up in 1 of 7 runs, in GetCompleteCameraInfoObject), and every ArmState built at
# 100 Hz pays for the registration. Fast DDS 2.9.1 also crashes on received TypeObjects
# (services/common participant.hpp). Other tools get the types from these IDL files.
set(FASTDDSGEN_FLAGS -cs -replace)

set(idl_paths)
set(gen_outputs)
set(gen_sources)
foreach(name IN LISTS IWM_IDL_FILES)
  list(APPEND idl_paths "${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl")
  foreach(suffix "" PubSubTypes)
    list(APPEND gen_outputs "${gen_dir}/iwm/msg/${name}${suffix}.cxx" "${gen_dir}/iwm/msg/${name}${suffix}.h")
    list(APPEND gen_sources "${gen_dir}/iwm/msg/${name}${suffix}.cxx")
  endforeach()
endforeach()

# One run for all files: fastddsgen also generates every included file, so per-file runs would
# write common.* several times (and race in parallel builds); one JVM start is also faster.
add_custom_command(
  OUTPUT ${gen_outputs}
  COMMAND ${FASTDDSGEN} ${FASTDDSGEN_FLAGS} -I "${CMAKE_CURRENT_SOURCE_DIR}" -d "${gen_dir}/iwm/msg"
          ${idl_paths}
  DEPENDS ${idl_paths}
  COMMENT "fastddsgen: generating C++ for ${IWM_IDL_FILES}"
  VERBATIM)

add_library(iwm_idl STATIC ${gen_sources})
add_library(iwm::idl ALIAS iwm_idl)
# Generated code includes its siblings by bare name ("common.h"): expose both roots.
target_include_directories(iwm_idl SYSTEM PUBLIC "${gen_dir}" "${gen_dir}/iwm/msg")
target_link_libraries(iwm_idl PUBLIC fastrtps fastcdr)
target_compile_features(iwm_idl PUBLIC cxx_std_20)
set_target_properties(iwm_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ROS 2's conventions on the same DDS (the `ros2` config section, docs/interop.md): the standard
# messages iwm mirrors its soil data to, and iwm_msgs (deploy/ros2/iwm_msgs has the same as a
# ROS 2 package). Generated like the rest, into their own library.
set(IWM_ROS2_IDL_FILES builtin_interfaces std_msgs geometry_msgs sensor_msgs iwm_msgs)
set(ros2_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/generated/ros2")
file(MAKE_DIRECTORY "${ros2_gen_dir}")
set(ros2_idl_paths)
set(ros2_gen_outputs)
set(ros2_gen_sources)
foreach(name IN LISTS IWM_ROS2_IDL_FILES)
  list(APPEND ros2_idl_paths "${CMAKE_CURRENT_SOURCE_DIR}/ros2/${name}.idl")
  foreach(suffix "" PubSubTypes)
    list(APPEND ros2_gen_outputs "${ros2_gen_dir}/${name}${suffix}.cxx" "${ros2_gen_dir}/${name}${suffix}.h")
    list(APPEND ros2_gen_sources "${ros2_gen_dir}/${name}${suffix}.cxx")
  endforeach()
endforeach()
add_custom_command(
  OUTPUT ${ros2_gen_outputs}
  COMMAND ${FASTDDSGEN} ${FASTDDSGEN_FLAGS} -I "${CMAKE_CURRENT_SOURCE_DIR}/ros2" -d "${ros2_gen_dir}"
          ${ros2_idl_paths}
  DEPENDS ${ros2_idl_paths}
  COMMENT "fastddsgen: generating C++ for the ROS 2 messages ${IWM_ROS2_IDL_FILES}"
  VERBATIM)
add_library(iwm_ros2_idl STATIC ${ros2_gen_sources})
target_include_directories(iwm_ros2_idl SYSTEM PUBLIC "${ros2_gen_dir}")
target_link_libraries(iwm_ros2_idl PUBLIC fastrtps fastcdr)
target_compile_features(iwm_ros2_idl PUBLIC cxx_std_20)
set_target_properties(iwm_ros2_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
