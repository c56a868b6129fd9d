// Test double of libfranka-common's research_interface/robot/service_types.h: only the enum
// the iwm Franka backend names (libfranka >= 0.13, Robot::start*Control's parameter).
#pragma once
#include <cstdint>

namespace research_interface {
namespace robot {
struct Move {
  enum class ControllerMode : uint32_t { kJointImpedance, kCartesianImpedance, kExternalController };
};
}  // namespace robot
}  // namespace research_interface
