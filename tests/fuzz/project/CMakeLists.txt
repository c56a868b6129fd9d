# The libFuzzer harnesses, a project of its own because they need clang
# (-fsanitize=fuzzer,address,undefined) while the main build is g++. The sources under test are
# compiled here read-only from the tree; the IDL's generated C++ comes from the main build.
#   cmake -S tests/fuzz/project -B B -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
#         -DIWM_SOURCE_DIR=<repo> -DIWM_GENERATED_DIR=<main build>/idl/generated/iwm/msg
cmake_minimum_required(VERSION 3.20)
project(iwm_fuzz C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "iwm_fuzz needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()
if(NOT IWM_SOURCE_DIR OR NOT EXISTS "${IWM_GENERATED_DIR}/camera.h")
  message(FATAL_ERROR "set IWM_SOURCE_DIR and IWM_GENERATED_DIR (the main build's idl/generated/iwm/msg)")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(PCL 1.12 REQUIRED COMPONENTS common io)

# Sanitizers abort on the first finding, so libFuzzer reports it as a crash with its input.
set(sanitize address,undefined)
add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,${sanitize}
                    -fno-sanitize-recover=all)
add_link_options(-fsanitize=fuzzer,${sanitize})

set(src "${IWM_SOURCE_DIR}/services")

add_executable(config_fuzz config_fuzz.cpp "${src}/common/src/config.cpp")
target_include_directories(config_fuzz PRIVATE "${src}/common/include")
target_link_libraries(config_fuzz PRIVATE yaml-cpp Eigen3::Eigen)

add_executable(cloud_io_fuzz cloud_io_fuzz.cpp "${src}/camera/src/core/cloud_io.cpp")
target_include_directories(cloud_io_fuzz PRIVATE "${src}/camera/include")
target_include_directories(cloud_io_fuzz SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(cloud_io_fuzz PRIVATE pcl_common pcl_io Eigen3::Eigen)

set(gen "${IWM_GENERATED_DIR}")
add_executable(pointcloud_fuzz pointcloud_fuzz.cpp
  "${gen}/common.cxx" "${gen}/camera.cxx" "${gen}/cameraPubSubTypes.cxx" "${gen}/soil.cxx"
  "${src}/soil_surface/src/adapter/convert.cpp" "${src}/soil_surface/src/core/types.cpp"
  "${src}/soil_surface/src/core/crop_filter.cpp")
target_include_directories(pointcloud_fuzz PRIVATE "${src}/soil_surface/include"
                           "${src}/soil_surface/src/adapter")
target_include_directories(pointcloud_fuzz SYSTEM PRIVATE "${gen}")
target_link_libraries(pointcloud_fuzz PRIVATE fastrtps fastcdr Eigen3::Eigen)

# Serialized PointCloud seeds written by the real type support (not a fuzzer).
add_executable(pointcloud_seeds pointcloud_seeds.cpp "${gen}/common.cxx" "${gen}/camera.cxx"
                                "${gen}/cameraPubSubTypes.cxx")
target_include_directories(pointcloud_seeds SYSTEM PRIVATE "${gen}")
target_link_libraries(pointcloud_seeds PRIVATE fastrtps fastcdr)
set_target_properties(pointcloud_seeds PROPERTIES COMPILE_OPTIONS "-g;-O1" LINK_OPTIONS "")

# The climate topics into the scheduler's climate record (iwm/scheduler/climate_record.hpp).
add_executable(climate_fuzz climate_fuzz.cpp
  "${gen}/common.cxx" "${gen}/greenhouse.cxx" "${gen}/greenhousePubSubTypes.cxx"
  "${src}/common/src/eto.cpp" "${src}/scheduler/src/core/climate_record.cpp")
target_include_directories(climate_fuzz PRIVATE "${src}/common/include"
                           "${src}/scheduler/include" "${src}/scheduler/src/adapter")
target_include_directories(climate_fuzz SYSTEM PRIVATE "${gen}")
target_link_libraries(climate_fuzz PRIVATE fastrtps fastcdr)

add_executable(climate_seeds climate_seeds.cpp "${gen}/common.cxx" "${gen}/greenhouse.cxx"
                             "${gen}/greenhousePubSubTypes.cxx")
target_include_directories(climate_seeds SYSTEM PRIVATE "${gen}")
target_link_libraries(climate_seeds PRIVATE fastrtps fastcdr)
set_target_properties(climate_seeds PROPERTIES COMPILE_OPTIONS "-g;-O1" LINK_OPTIONS "")
