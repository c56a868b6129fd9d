#pragma once
// The geometry every workstation service must agree on (section `workstation` of the config):
// the table, where a container stands when the UGV has brought it, the robot's reach, the
// hand-eye calibration and the observation pose of the camera. Base frame L_0: origin at the
// robot base, +y towards the container, +z up. Metres.

#include <Eigen/Geometry>

#include <string>

#include "iwm/common/config.hpp"

namespace iwm::common {

struct Workstation {
  std::string arm_id = "panda";
  std::string camera_id = "d435";
  double table_z = 0.0;                        ///< table top z_TT, m
  Eigen::Vector2d pot_center{0.0, 0.55};       ///< container axis on the table (x, y), m
  double reach_x_min = -0.35;                  ///< Eq. 1 reach box, m
  double reach_x_max = 0.35;
  double reach_y_max = 0.85;
  Eigen::Isometry3d T_flange_camera = Eigen::Isometry3d::Identity();  ///< hand-eye T_f^c
  Eigen::Vector3d observe_camera_position{0.0, 0.22, 0.62};  ///< camera origin when observing
  Eigen::Vector3d observe_look_at{0.0, 0.55, 0.12};          ///< point the optical axis aims at
};

/// Schema of the `workstation` section.
const Schema& workstation_schema();
/// Typed view of loaded `workstation` params. Throws ConfigError when the hand-eye transform
/// is not rigid.
Workstation workstation_from(const Params& p);
/// Loads the `workstation` section of `path` (defaults when path is empty).
Workstation load_workstation(const std::string& path);

/// The camera pose that looks from `eye` at `target` with the image x axis horizontal
/// (optical frame: z forward, x right, y down). Used for the observation pose.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

/// Flange orientation while probing: the probe (flange z) pointing down -z of the base; at yaw
/// 0 the flange x along base x (the Panda's orientation at q = 0), turned by `yaw_rad` about
/// the vertical. The probe is round, so the yaw only decides on which side of the probe the
/// camera beside the flange is: the soil-surface planner chooses it clear of the plant.
Eigen::Matrix3d probe_down_rotation(double yaw_rad = 0.0);

}  // namespace iwm::common
