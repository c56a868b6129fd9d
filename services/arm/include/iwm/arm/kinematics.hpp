#pragma once
// Franka Emika Panda kinematics from its published modified (Craig) Denavit-Hartenberg
// parameters: T_{i-1}^i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i), seven
// revolute joints plus the flange (d = 0.107 m along joint 7's axis). Base frame L_0 is the
// robot base; metres and radians throughout.

#include <Eigen/Geometry>
#include <array>

namespace iwm::arm {

using JointVector = Eigen::Matrix<double, 7, 1>;
using Jacobian = Eigen::Matrix<double, 6, 7>;

/// One modified-DH row: a_{i-1} (m), d_i (m), alpha_{i-1} (rad).
struct DhRow {
  double a;
  double d;
  double alpha;
};

/// Options of the damped-least-squares inverse.
struct IkOptions {
  int max_iterations = 300;
  double damping = 0.02;                ///< lambda of J^T (J J^T + lambda^2 I)^-1
  double position_tolerance = 1e-5;     ///< m
  double orientation_tolerance = 1e-4;  ///< rad
  double max_step = 0.2;                ///< largest joint change per iteration, rad
  double nullspace_gain = 0.05;         ///< pull towards rest_posture in the null space
};

struct IkResult {
  JointVector q = JointVector::Zero();
  bool converged = false;
  int iterations = 0;
  double position_error = 0.0;     ///< m
  double orientation_error = 0.0;  ///< rad
};

class PandaKinematics {
 public:
  static constexpr double kFlangeOffset = 0.107;  ///< m, along joint 7's axis

  /// The seven joint rows (a_{i-1}, d_i, alpha_{i-1}).
  static const std::array<DhRow, 7>& dh();
  static JointVector lower_limits();
  static JointVector upper_limits();
  /// The "ready" posture {0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4}; default rest posture of the IK.
  static JointVector ready_posture();

  /// T_0^f(q): flange pose in the base frame.
  Eigen::Isometry3d forward(const JointVector& q) const;
  /// T_0^i for i = 1..7 (index 0..6) and the flange (index 7).
  std::array<Eigen::Isometry3d, 8> frames(const JointVector& q) const;
  /// Geometric Jacobian of the flange origin in the base frame: rows v (m/s) then omega (rad/s).
  Jacobian jacobian(const JointVector& q) const;
  /// Damped least squares from `seed` towards the flange pose `T_0_f`, joint limits enforced,
  /// null-space pull towards `rest` (ready_posture when not given).
  IkResult inverse(const Eigen::Isometry3d& T_0_f, const JointVector& seed,
                   const IkOptions& options = {}) const;
  IkResult inverse(const Eigen::Isometry3d& T_0_f, const JointVector& seed,
                   const IkOptions& options, const JointVector& rest) const;
};

}  // namespace iwm::arm
