// Test double of libfranka's franka/active_control_base.h (>= 0.13): the external-loop control
// the iwm backend drives, readOnce / writeOnce(CartesianPose).
#pragma once
#include <utility>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/robot_state.h>

namespace franka {
class ActiveControlBase {
 public:
  virtual ~ActiveControlBase() = default;
  virtual std::pair<RobotState, Duration> readOnce() = 0;
  virtual void writeOnce(const CartesianPose& motion_generator_input) = 0;

 protected:
  ActiveControlBase() = default;
};
}  // namespace franka
