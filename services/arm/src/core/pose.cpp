#include "iwm/arm/pose.hpp"

#include <cmath>

namespace iwm::arm {

Eigen::Isometry3d observation_flange_pose(const iwm::common::Workstation& ws) {
  const Eigen::Isometry3d T_0_c =
      iwm::common::look_at(ws.observe_camera_position, ws.observe_look_at);
  return T_0_c * ws.T_flange_camera.inverse();
}

Eigen::Vector3d tip_of(const Eigen::Isometry3d& T_0_f, double tool_length_m) {
  return T_0_f * Eigen::Vector3d(0.0, 0.0, tool_length_m);
}

Eigen::Isometry3d flange_for_tip(const Eigen::Vector3d& tip, const Eigen::Matrix3d& R,
                                 double tool_length_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = tip - R.col(2) * tool_length_m;
  return T;
}

JointVector seed_towards(const Eigen::Vector3d& p) {
  JointVector q = PandaKinematics::ready_posture();
  q(0) = std::atan2(p.y(), p.x());
  return q;
}

}  // namespace iwm::arm
