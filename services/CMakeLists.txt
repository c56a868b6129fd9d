add_subdirectory(common)
# One folder per service: <svc>/ builds iwm_<svc>_core (no DDS), the adapter and the executable.
foreach(svc sim camera soil_surface arm probe ugv scheduler)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${svc}/CMakeLists.txt")
    add_subdirectory(${svc})
  endif()
endforeach()
