#pragma once
// The robot behind the sampler: one synchronous 1 kHz exchange of a Cartesian position command
// for a measurement.
//
// A real Franka Panda backend (libfranka, not built here) implements this interface as
// follows: franka::Robot::control() runs a franka::CartesianPose motion generator callback at
// 1 kHz on its own real-time thread; exchange() hands the command x_c to that callback (the
// callback builds O_T_EE_c from x_c and the tool orientation, keeping the velocity,
// acceleration and jerk limits franka checks) and returns the franka::RobotState of the next
// tick: the measured tool position from O_T_EE (joint encoders: the robot's own elasticity
// is not seen, so it shows up in the compliance), the external force O_F_ext_hat_K (the
// dynamics-model estimate the paper uses: noisy, with a pose- and velocity-dependent bias),
// q and dq, and the robot time. A missed tick (communication_constraints_violation), a
// reflex or a control exception sets valid = false; the sampler's watchdog then stops.
// reset_to() would be a joint motion generator to a posture before control starts.

#include <Eigen/Core>
#include <cstdint>

namespace iwm::arm {

/// One measurement of the arm, base frame.
struct ArmMeasurement {
  double stamp_s = 0.0;                                ///< backend time of the measurement, s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< measured probe-tip position, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s
  Eigen::Vector3d force = Eigen::Vector3d::Zero();     ///< estimated external force on the tool, N
  bool valid = true;                                   ///< false: communication or robot fault
  std::uint64_t force_seq = 0;  ///< increments with every fresh force estimate
};

class ArmBackend {
 public:
  virtual ~ArmBackend() = default;
  /// Sends the commanded tip position x_c (m, base frame), waits one control period `dt` and
  /// returns the measurement of the new tick.
  virtual ArmMeasurement exchange(const Eigen::Vector3d& x_c, double dt) = 0;
  /// The latest measurement without commanding.
  virtual ArmMeasurement measure() const = 0;
  /// Places the arm at rest at `position` (simulation; a real arm would move there first).
  virtual void reset_to(const Eigen::Vector3d& position) = 0;
};

}  // namespace iwm::arm
