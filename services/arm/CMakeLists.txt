# iwm_arm_core: kinematics, the adaptive impedance controller, the sampling sequence and the
# simulated arm/soil backend. Pure: Eigen + iwm_common (config), no DDS.
add_library(iwm_arm_core STATIC
  src/core/kinematics.cpp
  src/core/impedance.cpp
  src/core/sampler.cpp
  src/core/sim_backend.cpp
  src/core/simulate.cpp
  src/core/params.cpp
  src/core/pose.cpp
  src/core/views.cpp)
add_library(iwm::arm_core ALIAS iwm_arm_core)
target_include_directories(iwm_arm_core PUBLIC include)
target_link_libraries(iwm_arm_core PUBLIC iwm_common Eigen3::Eigen)
iwm_target_defaults(iwm_arm_core)

# The DDS adapter (ArmNode): the only place that converts messages <-> domain types.
add_library(iwm_arm_adapter STATIC src/adapter/arm_node.cpp src/adapter/arm_device.cpp)
target_include_directories(iwm_arm_adapter PUBLIC src/adapter)
target_link_libraries(iwm_arm_adapter PUBLIC iwm_arm_core iwm_dds iwm_ros2 Threads::Threads)
iwm_target_defaults(iwm_arm_adapter)

# A real Panda (arm.backend franka) through libfranka's external-loop API (>= 0.13), built only
# when libfranka is found (it is not a Debian package: install it from Franka Robotics and point
# CMAKE_PREFIX_PATH at it). Without it the same source is compiled and tested against a test
# double of libfranka's declarations (tests/unit/arm/franka_double).
find_package(Franka 0.13 QUIET CONFIG)
if(Franka_FOUND)
  add_library(iwm_arm_franka STATIC src/franka/franka_backend.cpp)
  target_link_libraries(iwm_arm_franka PUBLIC iwm_arm_core Franka::Franka)
  iwm_target_defaults(iwm_arm_franka)
  target_link_libraries(iwm_arm_adapter PUBLIC iwm_arm_franka)
  target_compile_definitions(iwm_arm_adapter PRIVATE IWM_HAVE_FRANKA=1)
  message(STATUS "iwm_arm: libfranka ${Franka_VERSION} found, arm.backend franka built")
else()
  message(STATUS "iwm_arm: libfranka (>= 0.13) not found, arm.backend franka not built (sim only)")
endif()

# Hand-eye calibration: the ChArUco board simulated and detected (OpenCV aruco), AX = XB and
# the reprojection refinement. Pure: no DDS.
add_library(iwm_arm_calib STATIC
  src/calibration/charuco_sim.cpp
  src/calibration/hand_eye.cpp)
target_include_directories(iwm_arm_calib PUBLIC include)
target_link_libraries(iwm_arm_calib PUBLIC iwm_arm_core ${OpenCV_LIBS})
target_include_directories(iwm_arm_calib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
iwm_target_defaults(iwm_arm_calib)

# The executable: the `simulate` and `calibrate-hand-eye` subcommands and main.
add_executable(iwm_arm
  src/main.cpp
  src/cli/simulate_command.cpp
  src/cli/calibrate_command.cpp)
target_include_directories(iwm_arm PRIVATE src)
target_link_libraries(iwm_arm PRIVATE iwm_arm_adapter iwm_arm_calib nlohmann_json::nlohmann_json)
iwm_target_defaults(iwm_arm)
