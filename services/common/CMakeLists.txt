# iwm_common: configuration, logging, clock, shutdown, CLI and the shared workstation/greenhouse
# descriptions, the command ledger (SQLite). Pure: no DDS.
add_library(iwm_common STATIC
  src/config.cpp
  src/log.cpp
  src/clock.cpp
  src/shutdown.cpp
  src/cli.cpp
  src/workstation.cpp
  src/greenhouse.cpp
  src/ledger.cpp
  src/eto.cpp)
add_library(iwm::common ALIAS iwm_common)
target_include_directories(iwm_common PUBLIC include)
target_link_libraries(iwm_common PUBLIC yaml-cpp spdlog::spdlog CLI11::CLI11 Eigen3::Eigen
                                  PRIVATE SQLite::SQLite3)
target_compile_definitions(iwm_common PRIVATE IWM_DEFAULT_CONFIG_DIR="${IWM_CONFIG_DIR}")
iwm_target_defaults(iwm_common)

# iwm_dds: the Fast DDS runtime (participant from XML profiles, QoS classes, topics, typed
# writers/readers, conversions).
add_library(iwm_dds STATIC
  src/participant.cpp
  src/qos.cpp
  src/convert.cpp
  src/health.cpp)
add_library(iwm::dds ALIAS iwm_dds)

# The ROS 2 mirror of the soil data (`ros2.enabled`): the services that publish it link it.
add_library(iwm_ros2 STATIC src/ros2.cpp)
target_link_libraries(iwm_ros2 PUBLIC iwm_dds iwm_ros2_idl)
iwm_target_defaults(iwm_ros2)
target_include_directories(iwm_dds PUBLIC include)
target_link_libraries(iwm_dds PUBLIC iwm_common iwm_idl fastrtps fastcdr Threads::Threads)
# sd_notify (readiness and the systemd watchdog) when libsystemd is there; without it the
# services run the same and simply do not notify (deploy/install-deps.sh installs it).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(SYSTEMD QUIET IMPORTED_TARGET libsystemd)
endif()
if(SYSTEMD_FOUND)
  target_link_libraries(iwm_dds PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(iwm_dds PRIVATE IWM_HAVE_SYSTEMD=1)
else()
  message(WARNING "libsystemd not found: services will not notify systemd (deploy/install-deps.sh)")
  target_compile_definitions(iwm_dds PRIVATE IWM_HAVE_SYSTEMD=0)
endif()
iwm_target_defaults(iwm_dds)

# iwm_plot: line plots to PNG on OpenCV, for reports and benchmark figures.
add_library(iwm_plot STATIC src/plot.cpp)
target_include_directories(iwm_plot PUBLIC include)
target_include_directories(iwm_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(iwm_plot PUBLIC opencv_core opencv_imgproc opencv_imgcodecs)
iwm_target_defaults(iwm_plot)
