# One folder per component; each owns its tests.
add_subdirectory(common)
foreach(component IN LISTS IWM_SERVICES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt")
    add_subdirectory(${component})
  endif()
endforeach()
