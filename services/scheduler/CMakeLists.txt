# iwm_scheduler_core: water balance, planner, visit state machine, SQLite store, reports.
# No DDS. Links the assessment library of the probe service (the fusion runs where the
# scheduler runs).
add_library(iwm_scheduler_core STATIC
  src/core/water_balance.cpp
  src/core/planner.cpp
  src/core/visit_queue.cpp
  src/core/visit.cpp
  src/core/store.cpp
  src/core/scheduler.cpp
  src/core/operator.cpp
  src/core/report.cpp
  src/core/truth_score.cpp
  src/core/container_filter.cpp
  src/core/climate_record.cpp
  src/core/ugv_fleet.cpp)
add_library(iwm::scheduler_core ALIAS iwm_scheduler_core)
target_include_directories(iwm_scheduler_core PUBLIC include)
target_link_libraries(iwm_scheduler_core PUBLIC iwm_common iwm_assessment SQLite::SQLite3
                                                nlohmann_json::nlohmann_json
                                         PRIVATE iwm_plot)
iwm_target_defaults(iwm_scheduler_core)

# simulate-season: the same core on the simulated world, without DDS, sensing through the
# workstation's own code (camera renderer, soil-surface pipeline, arm sampler, probe reader).
add_library(iwm_season STATIC src/core/season.cpp src/core/sensing_chain.cpp)
target_link_libraries(iwm_season PUBLIC iwm_scheduler_core iwm_sim_core
                                 PRIVATE iwm_camera_core iwm_soil_surface_core iwm_arm_core
                                         iwm_probe_core opencv_core)
target_include_directories(iwm_season SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
iwm_target_defaults(iwm_season)

# calibrate: fits the probe's curve and the assessment's models from stored visits.
add_library(iwm_calibration STATIC src/core/calibration.cpp)
target_link_libraries(iwm_calibration PUBLIC iwm_scheduler_core iwm_probe_core
                                      PRIVATE nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_calibration)

add_library(iwm_scheduler_adapter STATIC src/adapter/scheduler_node.cpp)
target_include_directories(iwm_scheduler_adapter PUBLIC include)
target_link_libraries(iwm_scheduler_adapter PUBLIC iwm_scheduler_core iwm_dds iwm_ros2
                                            PRIVATE nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_scheduler_adapter)

add_executable(iwm_scheduler src/main.cpp)
target_link_libraries(iwm_scheduler PRIVATE iwm_scheduler_adapter iwm_season iwm_calibration
                                            nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_scheduler)
