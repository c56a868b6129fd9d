add_subdirectory(common)
# One folder per service: <svc>/ builds iwm_<svc>_core (no DDS), the adapter and the executable.
set(IWM_SERVICES "sim;camera;soil_surface;arm;probe;ugv;scheduler;dashboard"
    CACHE STRING "Services to build (all by default)")
foreach(svc IN LISTS IWM_SERVICES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${svc}/CMakeLists.txt")
    add_subdirectory(${svc})
  endif()
endforeach()
