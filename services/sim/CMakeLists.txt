# iwm_sim_core: the simulated greenhouse world (water balance, the soil's own physics, clock).
# Pure: no DDS, and no estimator's header (the world must be as independent of them as reality). The scheduler's simulate-season drives it directly.
add_library(iwm_sim_core STATIC
  src/core/world.cpp
  src/core/climate.cpp
  src/core/drain_gauge.cpp
  src/core/soil_physics.cpp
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
