cmake_minimum_required(VERSION 3.22)
# C is needed as well: PCL's io component finds VTK, whose config wants MPI::MPI_C.
project(iwm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(IWM_WERROR "Treat warnings as errors" OFF)
option(IWM_BUILD_TESTS "Build the tests" ON)
option(IWM_BUILD_BENCH "Build the benchmarks in tests/bench" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# iwm_target_defaults(<target>): the standard, the warnings and the optional -Werror every
# target of ours gets. Third-party headers come in as SYSTEM so their warnings stay theirs.
function(iwm_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-unused-parameter)
  if(IWM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(PCL 1.12 REQUIRED COMPONENTS common io octree sample_consensus segmentation filters)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(octomap REQUIRED)

# Where executables find config/ and the DDS profiles when IWM_CONFIG_DIR is not set.
set(IWM_CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/config")

if(IWM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(idl)
add_subdirectory(services)
if(IWM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
