# Benchmarks and evaluation harnesses (docs/BENCHMARKS.md has the results and the commands).
# Built with the project, not run by ctest: they measure, they do not pass or fail.
if(NOT IWM_BUILD_BENCH)
  return()
endif()
find_package(benchmark REQUIRED)
foreach(dir perception arm assessment scheduler graph)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
