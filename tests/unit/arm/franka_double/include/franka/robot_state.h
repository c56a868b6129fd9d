// Test double of libfranka's franka/robot_state.h (the fields the iwm backend reads).
#pragma once
#include <array>

#include <franka/duration.h>

namespace franka {
enum class RobotMode { kOther, kIdle, kMove, kGuiding, kReflex, kUserStopped, kAutomaticErrorRecovery };

struct RobotState {
  std::array<double, 16> O_T_EE{};  ///< column-major
  std::array<double, 16> F_T_NE{};  ///< flange to nominal end effector (Desk)
  std::array<double, 7> q{}, dq{};
  std::array<double, 6> O_F_ext_hat_K{};
  std::array<double, 16> O_T_EE_c{};
  std::array<double, 6> O_dP_EE_c{};
  std::array<double, 6> O_ddP_EE_c{};
  double control_command_success_rate{};
  RobotMode robot_mode = RobotMode::kUserStopped;
  Duration time{};
};
}  // namespace franka
