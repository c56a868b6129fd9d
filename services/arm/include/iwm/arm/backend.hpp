#pragma once
// The robot behind the sampler: one synchronous 1 kHz exchange of a Cartesian position command
// for a measurement.
//
// Backends: the simulated arm and soil (sim_backend.hpp) and a real Franka Panda through
// libfranka's external-loop API (franka_backend.hpp, built when libfranka is found): there
// exchange() is one writeOnce(CartesianPose) / readOnce() tick, the measurement the tip's
// O_T_EE and the estimated external force O_F_ext_hat_K; a reflex or a lost link makes it
// invalid (the sampler's watchdog stops) until the backend has recovered.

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
