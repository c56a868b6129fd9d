include(GoogleTest)
add_subdirectory(unit)
# The graph tests need every service.
set(iwm_all_services TRUE)
foreach(svc sim camera soil_surface arm probe ugv scheduler)
  if(NOT svc IN_LIST IWM_SERVICES)
    set(iwm_all_services FALSE)
  endif()
endforeach()
set(iwm_test_dirs bench)
if(iwm_all_services)
  # system: two-host namespaces and fault injection; interop: Cyclone DDS; security: DDS
  # Security; fuzz: libFuzzer harnesses (clang). Each group has its own CTest label.
  list(PREPEND iwm_test_dirs integration system interop security fuzz)
  # browser: the dashboard in headless Chromium (Selenium) on a record and on the graph
  if("dashboard" IN_LIST IWM_SERVICES)
    list(APPEND iwm_test_dirs browser)
  endif()
endif()
foreach(dir IN LISTS iwm_test_dirs)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
