// Test double of libfranka's franka/control_types.h (the declarations the iwm backend uses;
// column-major 4x4 poses as in libfranka).
#pragma once
#include <array>

namespace franka {
enum class ControllerMode { kJointImpedance, kCartesianImpedance };
enum class RealtimeConfig { kEnforce, kIgnore };

struct Finishable {
  bool motion_finished = false;
};

class JointPositions : public Finishable {
 public:
  JointPositions(const std::array<double, 7>& joint_positions) noexcept : q(joint_positions) {}
  std::array<double, 7> q{};
};

class CartesianPose : public Finishable {
 public:
  CartesianPose(const std::array<double, 16>& cartesian_pose) noexcept : O_T_EE(cartesian_pose) {}
  std::array<double, 16> O_T_EE{};
};

inline JointPositions MotionFinished(JointPositions command) noexcept {
  command.motion_finished = true;
  return command;
}
inline CartesianPose MotionFinished(CartesianPose command) noexcept {
  command.motion_finished = true;
  return command;
}
}  // namespace franka
