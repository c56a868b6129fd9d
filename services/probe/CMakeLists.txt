# iwm_assessment: the feel-and-appearance fusion, the per-container history offsets
# (iwm/probe/history.hpp) and the forward soil models (iwm/probe/soil_models.hpp, header-only).
# Pure; the scheduler, sim and camera link it.
add_library(iwm_assessment STATIC
  src/assessment/assessment.cpp
  src/assessment/history.cpp
  src/assessment/refit.cpp)
add_library(iwm::assessment ALIAS iwm_assessment)
target_include_directories(iwm_assessment PUBLIC include)
target_link_libraries(iwm_assessment PUBLIC iwm_common)
iwm_target_defaults(iwm_assessment)

# iwm_probe_core: front end, backends, calibration, reader, config, subcommands. No DDS.
add_library(iwm_probe_core STATIC
  src/core/probe.cpp
  src/core/probe_config.cpp
  src/core/commands.cpp
  src/core/synthetic.cpp
  src/core/serial.cpp)
add_library(iwm::probe_core ALIAS iwm_probe_core)
target_include_directories(iwm_probe_core PUBLIC include)
target_link_libraries(iwm_probe_core PUBLIC iwm_assessment iwm_common
                                     PRIVATE nlohmann_json::nlohmann_json SQLite::SQLite3)
iwm_target_defaults(iwm_probe_core)

# The DDS adapter: ProbeRequest/SimTruth in, ProbeReading out, reads on a worker thread.
add_library(iwm_probe_adapter STATIC
  src/adapter/probe_node.cpp
  src/adapter/sim_soil_feed.cpp)
target_include_directories(iwm_probe_adapter PUBLIC include)
target_link_libraries(iwm_probe_adapter PUBLIC iwm_probe_core iwm_dds)
iwm_target_defaults(iwm_probe_adapter)

add_executable(iwm_probe src/main.cpp)
target_link_libraries(iwm_probe PRIVATE iwm_probe_adapter iwm_probe_core iwm_common)
iwm_target_defaults(iwm_probe)
