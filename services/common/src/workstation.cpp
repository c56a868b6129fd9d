#include "iwm/common/workstation.hpp"

#include <cmath>

namespace iwm::common {

const Schema& workstation_schema() {
  static const Schema schema = [] {
    Schema s("workstation");
    const Workstation d;
    s.add_string("arm_id", d.arm_id, "Key of the arm's ArmState");
    s.add_string("camera_id", d.camera_id, "Key of the camera's CameraInfo");
    s.add_double("table_z_m", d.table_z, "m", -1.0, 1.5, "Table top height z_TT, base frame");
    s.add_double_list("pot_center_m", {d.pot_center.x(), d.pot_center.y()}, "m", 2, -1.5, 1.5,
                      "Container axis (x, y) on the table when the UGV has delivered it");
    s.add_double_list("reach_m", {d.reach_x_min, d.reach_x_max, d.reach_y_max}, "m", 3, -2.0, 2.0,
                      "Eq. 1 reach box: x_min, x_max, y_max");
    s.add_double_list("hand_eye_T_flange_camera",
                      {0, -1, 0, 0.05,  //
                       1, 0, 0, 0.0,    //
                       0, 0, 1, 0.04,   //
                       0, 0, 0, 1},
                      "m", 16, {}, {},
                      "Hand-eye calibration T_f^c, row-major 4x4 (camera optical frame in the "
                      "flange frame)");
    s.add_double_list("observe_camera_position_m",
                      {d.observe_camera_position.x(), d.observe_camera_position.y(),
                       d.observe_camera_position.z()},
                      "m", 3, -2.0, 2.0, "Camera origin of the observation pose, base frame");
    s.add_double_list("observe_look_at_m",
                      {d.observe_look_at.x(), d.observe_look_at.y(), d.observe_look_at.z()}, "m",
                      3, -2.0, 2.0, "Point the optical axis aims at when observing, base frame");
    return s;
  }();
  return schema;
}

Workstation workstation_from(const Params& p) {
  Workstation w;
  w.arm_id = p.get_string("arm_id");
  w.camera_id = p.get_string("camera_id");
  w.table_z = p.get_double("table_z_m");
  const auto& c = p.get_double_list("pot_center_m");
  w.pot_center = {c[0], c[1]};
  const auto& r = p.get_double_list("reach_m");
  if (r[0] >= r[1]) throw ConfigError("workstation.reach_m", "x_min must be below x_max", p.origin());
  w.reach_x_min = r[0];
  w.reach_x_max = r[1];
  w.reach_y_max = r[2];
  const auto& m = p.get_double_list("hand_eye_T_flange_camera");
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const bool rigid = (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                     std::abs(R.determinant() - 1.0) < 1e-6 &&
                     M.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1));
  if (!rigid) {
    throw ConfigError("workstation.hand_eye_T_flange_camera",
                      "is not a rigid transform (rotation must be orthonormal with det +1, last "
                      "row 0 0 0 1)",
                      p.origin());
  }
  w.T_flange_camera.matrix() = M;
  const auto& e = p.get_double_list("observe_camera_position_m");
  w.observe_camera_position = {e[0], e[1], e[2]};
  const auto& t = p.get_double_list("observe_look_at_m");
  w.observe_look_at = {t[0], t[1], t[2]};
  if ((w.observe_look_at - w.observe_camera_position).norm() < 1e-3) {
    throw ConfigError("workstation.observe_look_at_m", "must differ from the camera position",
                      p.origin());
  }
  return w;
}

Workstation load_workstation(const std::string& path) {
  return workstation_from(workstation_schema().load_file(path));
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());  // horizontal, to the right of the view
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();     // looking straight down or up
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image down
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

Eigen::Matrix3d probe_down_rotation(double yaw_rad) {
  Eigen::Matrix3d R;
  R << 1, 0, 0,  //
      0, -1, 0,  //
      0, 0, -1;
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).matrix() * R;
}

}  // namespace iwm::common
