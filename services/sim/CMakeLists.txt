# iwm_sim_core: the simulated greenhouse world (water balance, soil surface, stiffness, clock).
# Pure: no DDS. The scheduler's simulate-season drives it directly.
add_library(iwm_sim_core STATIC
  src/core/world.cpp
  src/core/config.cpp)
add_library(iwm::sim_core ALIAS iwm_sim_core)
target_include_directories(iwm_sim_core PUBLIC include)
target_link_libraries(iwm_sim_core PUBLIC iwm_common)
iwm_target_defaults(iwm_sim_core)

# The DDS adapter and the executable.
add_library(iwm_sim_adapter STATIC src/adapter/sim_node.cpp)
target_include_directories(iwm_sim_adapter PUBLIC include)
target_link_libraries(iwm_sim_adapter PUBLIC iwm_sim_core iwm_dds)
iwm_target_defaults(iwm_sim_adapter)

add_executable(iwm_sim src/main.cpp)
target_link_libraries(iwm_sim PRIVATE iwm_sim_adapter nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_sim)

# The probe helper's header-only forward soil physics, when present: the world's stiffness then
# is the same truth the assessment inverts. Include path only (no link to its libraries).
if(EXISTS "${CMAKE_SOURCE_DIR}/services/probe/include/iwm/probe/soil_models.hpp")
  target_include_directories(iwm_sim_core PRIVATE "${CMAKE_SOURCE_DIR}/services/probe/include")
endif()
