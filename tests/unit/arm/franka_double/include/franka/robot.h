// Test double of libfranka's franka/robot.h (>= 0.13): the declarations the iwm Franka backend
// calls, with libfranka's signatures. Behind it (fake_robot.cpp) a simulated Panda that tracks
// its command exactly, pushes back from a soil spring, and throws where a real one would
// (an unreachable address, a discontinuous command, an injected reflex).
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <string>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/robot_state.h>
#include <research_interface/robot/service_types.h>

namespace franka {
constexpr double kDefaultCutoffFrequency = 100.0;

class ActiveControlBase;

class Robot {
 public:
  explicit Robot(const std::string& franka_address,
                 RealtimeConfig realtime_config = RealtimeConfig::kEnforce,
                 size_t log_size = 50);
  virtual ~Robot() noexcept;
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  void control(
      std::function<JointPositions(const RobotState&, franka::Duration)> motion_generator_callback,
      ControllerMode controller_mode = ControllerMode::kJointImpedance, bool limit_rate = false,
      double cutoff_frequency = kDefaultCutoffFrequency);
  virtual RobotState readOnce();
  void setCollisionBehavior(const std::array<double, 7>& lower_torque_thresholds,
                            const std::array<double, 7>& upper_torque_thresholds,
                            const std::array<double, 6>& lower_force_thresholds,
                            const std::array<double, 6>& upper_force_thresholds);
  void setCartesianImpedance(const std::array<double, 6>& K_x);
  void setK(const std::array<double, 16>& EE_T_K);
  void setEE(const std::array<double, 16>& NE_T_EE);
  void automaticErrorRecovery();
  virtual std::unique_ptr<ActiveControlBase> startCartesianPoseControl(
      const research_interface::robot::Move::ControllerMode& control_type);
};
}  // namespace franka
