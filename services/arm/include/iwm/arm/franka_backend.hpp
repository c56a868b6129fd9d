#pragma once
// The arm backend of a real Franka Panda through libfranka (>= 0.13, its external-loop API:
// Robot::startCartesianPoseControl, readOnce / writeOnce). Built only when CMake finds
// libfranka (`arm.backend: franka`); this header needs nothing of libfranka.
//
// - Start: connects (RealtimeConfig from arm.franka.realtime), sets the collision thresholds
//   and the Cartesian impedance, the end effector EE at the probe tip (tool_length along the
//   flange z, whatever Desk's nominal end effector is: F_T_NE from the robot state) and the
//   stiffness frame K = EE, so that O_T_EE is the tip and O_F_ext_hat_K the force on it.
// - reset_to(p): a joint motion (cosine profile, arm.franka.joint_speed_rad_s) to the IK of
//   the tip at p with the home orientation (the observation pose), before control starts.
// - exchange(x_c): one 1 kHz tick of Cartesian pose control: the command's translation is
//   x_c, its orientation the probing one from reorient() until the tip is back within 2 cm of
//   home after a sampling, then the home orientation, turning at most
//   arm.franka.rotation_speed_rad_s; franka::limitRate keeps
//   the command within arm.franka.max_velocity_m_s / max_acceleration_m_s2 / max_jerk_m_s3.
// - reorient(R): before a sampling, the flange turns in place to R (probe down, the request's
//   yaw), blocking, so that the probe is vertical before the approach starts.
// - Faults: a franka::Exception (a reflex, a lost link) ends the control; the measurement is
//   then invalid (the sampler's watchdog stops it and holds), and 1 s later exchange() runs
//   automaticErrorRecovery (every 2 s until it succeeds) and control starts again from where
//   the robot stands, so that the sampler retracts and reports `watchdog`.

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>

#include "iwm/arm/backend.hpp"
#include "iwm/arm/kinematics.hpp"

namespace iwm::arm {

struct FrankaOptions {
  std::string address;            ///< the robot's IP or hostname (arm.franka.address)
  bool realtime_enforce = true;   ///< false: RealtimeConfig::kIgnore (no PREEMPT_RT kernel)
  /// The sign that makes O_F_ext_hat_K's z the force pushing the tip up (check it once with a
  /// known push, docs/arm.md); +1 or -1.
  double force_sign = 1.0;
  std::array<double, 6> cartesian_stiffness{3000, 3000, 3000, 300, 300, 300};  ///< N/m, Nm/rad
  double collision_force_n = 60.0;    ///< the robot's reflex, above the sampler's force limit
  double collision_torque_nm = 60.0;
  double joint_speed_rad_s = 0.4;     ///< peak joint speed of reset_to
  double rotation_speed_rad_s = 0.5;  ///< orientation changes
  double max_velocity_m_s = 0.5;      ///< franka::limitRate of the Cartesian command
  double max_acceleration_m_s2 = 4.0;
  double max_jerk_m_s3 = 2000.0;
  double min_success_rate = 0.95;     ///< control_command_success_rate below: logged
};

class FrankaBackend final : public ArmBackend {
 public:
  /// Connects and configures the robot; std::runtime_error saying why when it cannot.
  /// \param R_home flange orientation at home (the observation pose)
  /// \param R_probe flange orientation while sampling, until reorient() sets another
  FrankaBackend(const FrankaOptions& options, double tool_length_m, const Eigen::Matrix3d& R_home,
                const Eigen::Vector3d& home_tip, const Eigen::Matrix3d& R_probe);
  ~FrankaBackend() override;

  ArmMeasurement exchange(const Eigen::Vector3d& x_c, double dt) override;
  ArmMeasurement measure() const override;
  void reset_to(const Eigen::Vector3d& position) override;

  /// Turns the flange in place to R (blocking) and probes with it from now on; false (and a
  /// fault) when the robot refuses.
  bool reorient(const Eigen::Matrix3d& R);
  /// The last fault ("" none): set by a franka::Exception, cleared by recover().
  const std::string& fault() const;
  /// automaticErrorRecovery() after a fault now (exchange() also does it 1 s after one);
  /// false with the fault kept when it fails.
  bool recover();
  /// Orientation commanded at the last tick (flange in base).
  Eigen::Matrix3d commanded_rotation() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::arm
