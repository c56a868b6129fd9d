# libFuzzer harnesses (label fuzz): the config loader, the PCD/PLY reader, the PointCloud
# sample from DDS into the soil-surface conversion, and the climate topics into the
# scheduler's climate record. They need clang, so a fixture configures
# and builds tests/fuzz/project (its own CMake project, clang-14, ASan + UBSan) into
# <build>/tests/fuzz/build, compiling the sources under test read-only and the IDL's
# generated C++ of this build; each harness then runs for a bounded time on its seed corpus
# (tests/fuzz/corpus/<harness>).
# Hardening over DDS (domain 230): malformed samples to every service of a running graph, then
# a valid visit. Needs only the main build.
add_executable(iwm_hardening_test hardening_test.cpp)
target_link_libraries(iwm_hardening_test PRIVATE iwm_dds SQLite::SQLite3 GTest::gtest_main)
target_include_directories(iwm_hardening_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/security")
target_compile_definitions(iwm_hardening_test PRIVATE
  IWM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IWM_BINARY_DIR="${PROJECT_BINARY_DIR}")
iwm_target_defaults(iwm_hardening_test)
add_test(NAME fuzz.hardening_dds COMMAND iwm_hardening_test)
set_tests_properties(fuzz.hardening_dds PROPERTIES
  LABELS fuzz TIMEOUT 400 RUN_SERIAL TRUE ENVIRONMENT "IWM_CONFIG_DIR=${IWM_CONFIG_DIR}")

find_program(IWM_CLANGXX NAMES clang++-14 clang++)
find_program(IWM_CLANG NAMES clang-14 clang)
if(NOT IWM_CLANGXX OR NOT IWM_CLANG)
  message(WARNING "clang not found: the fuzz tests are not added (deploy/install-deps.sh)")
  return()
endif()
set(IWM_FUZZ_SECONDS 20 CACHE STRING "seconds each libFuzzer harness runs in ctest")

set(fuzz_build "${CMAKE_CURRENT_BINARY_DIR}/build")
set(launcher "")
find_program(IWM_CCACHE ccache)
if(IWM_CCACHE)
  set(launcher "-DCMAKE_CXX_COMPILER_LAUNCHER=${IWM_CCACHE}")
endif()
add_test(NAME fuzz.build
  COMMAND ${CMAKE_COMMAND} -E env --unset=CXXFLAGS --unset=CFLAGS
          ${CMAKE_COMMAND} -S "${CMAKE_CURRENT_SOURCE_DIR}/project" -B "${fuzz_build}" -G Ninja
          -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=${IWM_CLANGXX}
          -DCMAKE_C_COMPILER=${IWM_CLANG} ${launcher} -DIWM_SOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DIWM_GENERATED_DIR=${PROJECT_BINARY_DIR}/idl/generated/iwm/msg)
add_test(NAME fuzz.compile COMMAND ${CMAKE_COMMAND} --build "${fuzz_build}" -j2)
set_tests_properties(fuzz.build PROPERTIES LABELS fuzz TIMEOUT 300 FIXTURES_SETUP iwm_fuzz_configured)
set_tests_properties(fuzz.compile PROPERTIES LABELS fuzz TIMEOUT 900
                     FIXTURES_REQUIRED iwm_fuzz_configured FIXTURES_SETUP iwm_fuzz_built)

foreach(harness config cloud_io pointcloud climate)
  set(generator "")
  if(harness STREQUAL "pointcloud" OR harness STREQUAL "climate")
    set(generator "${fuzz_build}/${harness}_seeds")
  endif()
  add_test(NAME fuzz.${harness}
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh" "${fuzz_build}/${harness}_fuzz"
            "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness}" "${CMAKE_CURRENT_BINARY_DIR}/work/${harness}"
            ${IWM_FUZZ_SECONDS} ${generator})
  set_tests_properties(fuzz.${harness} PROPERTIES LABELS fuzz TIMEOUT 120
                       FIXTURES_REQUIRED iwm_fuzz_built)
endforeach()
