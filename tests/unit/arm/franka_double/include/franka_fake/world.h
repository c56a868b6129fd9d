// What the Franka test double's robot is and does, set and read by the tests.
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace franka_fake {

struct World {
  // The robot.
  std::string reachable_address = "fake";    ///< any other address: NetworkException
  Eigen::Matrix<double, 7, 1> q = Eigen::Matrix<double, 7, 1>::Zero();
  Eigen::Isometry3d F_T_NE = Eigen::Isometry3d::Identity();  ///< Desk's end effector
  // The soil under the tip: force k (surface - z) pushing it up, from the surface down.
  double surface_z = -1.0;
  double stiffness_n_per_m = 2000.0;
  double force_sign = 1.0;  ///< how the double reports O_F_ext_hat_K (+1: force on the tool)
  // Faults: throw a ControlException at this Cartesian tick (0: never).
  long fail_at_tick = 0;
  std::string fail_reason = "communication_constraints_violation";
  // The largest step of a Cartesian command per 1 ms that the robot accepts (libfranka's
  // discontinuity reflexes); larger: ControlException.
  double max_step_m = 0.0025;       ///< 2.5 m/s
  double max_step_rad = 0.003;      ///< 3 rad/s
  // What happened.
  long cartesian_ticks = 0, joint_ticks = 0, recoveries = 0, controls_started = 0;
  double max_cartesian_step_m = 0.0, max_cartesian_step_rad = 0.0, max_joint_step_rad = 0.0;
  bool set_ee = false, set_k = false, set_collision = false, set_impedance = false;
  std::array<double, 16> NE_T_EE{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  Eigen::Isometry3d O_T_EE = Eigen::Isometry3d::Identity();  ///< the tip now
  bool faulted = false;
};

/// The one world of this process (reset it per test: `world() = World{}`).
World& world();

}  // namespace franka_fake
