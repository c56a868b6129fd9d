# iwm_ugv_core: the UGV mission state machine and its simulated backend. Pure: no DDS.
add_library(iwm_ugv_core STATIC
  src/core/ugv.cpp
  src/core/config.cpp)
add_library(iwm::ugv_core ALIAS iwm_ugv_core)
target_include_directories(iwm_ugv_core PUBLIC include)
target_link_libraries(iwm_ugv_core PUBLIC iwm_common Eigen3::Eigen)
iwm_target_defaults(iwm_ugv_core)

add_library(iwm_ugv_adapter STATIC src/adapter/ugv_node.cpp)
target_include_directories(iwm_ugv_adapter PUBLIC include)
target_link_libraries(iwm_ugv_adapter PUBLIC iwm_ugv_core iwm_dds PRIVATE nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_ugv_adapter)

add_executable(iwm_ugv src/main.cpp)
target_link_libraries(iwm_ugv PRIVATE iwm_ugv_adapter)
iwm_target_defaults(iwm_ugv)
