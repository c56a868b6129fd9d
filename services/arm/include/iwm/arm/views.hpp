#pragma once
// The views of one visit (issue 13): the observation pose plus views from other sides of the
// container, each a camera pose the Panda reaches (IK) without a link low over the table or in
// the container's column.

#include <string>
#include <vector>

#include "iwm/arm/kinematics.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::arm {

struct ViewPlanSettings {
  int views = 3;  ///< K, the observation pose included
  /// Candidate views look at the observation's look-at point from the observation's distance,
  /// at these elevations (deg above the table) and every azimuth_step_deg around the pot
  /// (azimuth 0: the robot's side, the observation pose's).
  std::vector<double> elevations_deg{55.0, 65.0, 75.0};
  double azimuth_step_deg = 30.0;
  double max_azimuth_deg = 150.0;  ///< |azimuth| beyond this: behind the pot, out of reach
  double link_clearance_m = 0.08;  ///< every joint frame and the camera this far above the table
  double pot_clearance_m = 0.06;   ///< and outside the pot's column (radius + this) below its top + 0.25 m
  double pot_radius_m = 0.11;
  double pot_height_m = 0.18;
  /// Moves between views are joint-linear; they are checked every this much of the largest
  /// joint's travel.
  double move_check_step_rad = 0.02;
};

struct PlannedView {
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_flange = Eigen::Isometry3d::Identity();
  JointVector q = JointVector::Zero();
  double azimuth_deg = 0.0, elevation_deg = 0.0;
};

/// Every joint frame from the elbow out and the camera above the table by link_clearance and
/// out of the pot's column (radius + pot_clearance, up to its top + 0.25 m).
bool configuration_clear(const common::Workstation& ws, const PandaKinematics& kin,
                         const ViewPlanSettings& s, const JointVector& q);
/// The joint-linear move q_a -> q_b keeps configuration_clear (checked every
/// s.move_check_step_rad of the largest joint's travel, both ends included).
bool move_clear(const common::Workstation& ws, const PandaKinematics& kin,
                const ViewPlanSettings& s, const JointVector& q_a, const JointVector& q_b);

/// Up to K views: [0] the observation pose, then greedily the reachable, collision-free
/// candidate farthest (in viewing direction) from those already chosen whose joint move from
/// the last chosen view and back to the observation pose is clear. Fewer than K when fewer are
/// reachable; empty with `why` when even the observation pose is not.
std::vector<PlannedView> plan_views(const common::Workstation& ws, const PandaKinematics& kin,
                                    const ViewPlanSettings& s, std::string* why = nullptr);

}  // namespace iwm::arm
