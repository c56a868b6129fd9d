# iwm_dashboard: the grower's live web view of the greenhouse and the operators' actions.
# iwm_dashboard_core: the live state, the scheduler's record read-only, the web server (HTTP
# with cpp-httplib, the pages embedded). No DDS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

set(IWM_WEB_DIR ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(IWM_WEB_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.hpp)
add_custom_command(
  OUTPUT ${IWM_WEB_HEADER}
  COMMAND ${CMAKE_COMMAND} -DSRC=${IWM_WEB_DIR} -DOUT=${IWM_WEB_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${IWM_WEB_DIR}/index.html ${IWM_WEB_DIR}/app.js ${IWM_WEB_DIR}/style.css
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the dashboard's web UI")

add_library(iwm_dashboard_core STATIC
  src/core/state.cpp
  src/core/history.cpp
  src/core/server.cpp
  src/core/config.cpp
  ${IWM_WEB_HEADER})
add_library(iwm::dashboard_core ALIAS iwm_dashboard_core)
target_include_directories(iwm_dashboard_core PUBLIC include
                                              PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(iwm_dashboard_core PUBLIC iwm_common nlohmann_json::nlohmann_json SQLite::SQLite3
                                         Threads::Threads PRIVATE PkgConfig::HTTPLIB)
iwm_target_defaults(iwm_dashboard_core)

add_library(iwm_dashboard_adapter STATIC src/adapter/dashboard_node.cpp)
target_include_directories(iwm_dashboard_adapter PUBLIC include)
target_link_libraries(iwm_dashboard_adapter PUBLIC iwm_dashboard_core iwm_dds iwm_common)
iwm_target_defaults(iwm_dashboard_adapter)

add_executable(iwm_dashboard src/main.cpp)
target_link_libraries(iwm_dashboard PRIVATE iwm_dashboard_adapter)
iwm_target_defaults(iwm_dashboard)
