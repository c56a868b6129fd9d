#pragma once
// Tool poses of the arm service: the observation pose from the shared workstation geometry and
// the probe-down pose of the sampling, as flange poses for the kinematics.

#include <Eigen/Geometry>

#include "iwm/arm/kinematics.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::arm {

/// The probing orientation (common/workstation.hpp): probe down, turned by a yaw.
using common::probe_down_rotation;

/// Flange pose of the observation pose: camera at observe_camera_position looking at
/// observe_look_at, flange = camera * inverse(T_f^c).
Eigen::Isometry3d observation_flange_pose(const iwm::common::Workstation& ws);

/// Probe tip of a flange pose: flange origin + tool_length along the flange z axis.
Eigen::Vector3d tip_of(const Eigen::Isometry3d& T_0_f, double tool_length_m);

/// Flange pose putting the tip at `tip` with orientation `R` (flange frame in base).
Eigen::Isometry3d flange_for_tip(const Eigen::Vector3d& tip, const Eigen::Matrix3d& R,
                                 double tool_length_m);

/// A seed posture for the IK turned towards `p` about joint 1.
JointVector seed_towards(const Eigen::Vector3d& p);

}  // namespace iwm::arm
