#include "iwm/arm/views.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "iwm/arm/pose.hpp"

namespace iwm::arm {

namespace {

constexpr double kDeg = M_PI / 180.0;

/// IK for a camera pose, trying rolls about the optical axis (the image's orientation does not
/// matter to the map); nullopt when no roll is reachable and clear of the workstation.
std::optional<PlannedView> reach(const common::Workstation& ws, const PandaKinematics& kin,
                                 const ViewPlanSettings& s, const Eigen::Isometry3d& T_cam) {
  const Eigen::Isometry3d X_inv = ws.T_flange_camera.inverse();
  for (const double roll : {0.0, 90.0, -90.0, 180.0}) {
    Eigen::Isometry3d T_c = T_cam;
    T_c.linear() = T_cam.linear() * Eigen::AngleAxisd(roll * kDeg, Eigen::Vector3d::UnitZ()).matrix();
    const Eigen::Isometry3d T_f = T_c * X_inv;
    const IkResult ik = kin.inverse(T_f, seed_towards(T_f.translation()));
    if (!ik.converged || ik.position_error > 1e-4 || ik.orientation_error > 1e-3) continue;
    if (!configuration_clear(ws, kin, s, ik.q)) continue;
    PlannedView v;
    v.T_base_camera = T_c;
    v.T_base_flange = kin.forward(ik.q);
    v.q = ik.q;
    return v;
  }
  return std::nullopt;
}

}  // namespace

bool configuration_clear(const common::Workstation& ws, const PandaKinematics& kin,
                         const ViewPlanSettings& s, const JointVector& q) {
  // The links above the table and out of the pot's column (frames 3..7, the flange and the
  // camera: joints 1-2 sit on the base).
  const auto frames = kin.frames(q);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 2; i < frames.size(); ++i) points.push_back(frames[i].translation());
  points.push_back((kin.forward(q) * ws.T_flange_camera).translation());
  for (const auto& p : points) {
    const double r = (p.head<2>() - ws.pot_center).norm();
    if (p.z() < ws.table_z + s.link_clearance_m ||
        (r < s.pot_radius_m + s.pot_clearance_m && p.z() < ws.table_z + s.pot_height_m + 0.25)) {
      return false;
    }
  }
  return true;
}

bool move_clear(const common::Workstation& ws, const PandaKinematics& kin,
                const ViewPlanSettings& s, const JointVector& q_a, const JointVector& q_b) {
  const double span = (q_b - q_a).cwiseAbs().maxCoeff();
  const int n = std::max(1, static_cast<int>(std::ceil(span / s.move_check_step_rad)));
  for (int k = 0; k <= n; ++k) {
    if (!configuration_clear(ws, kin, s, q_a + (q_b - q_a) * (static_cast<double>(k) / n))) {
      return false;
    }
  }
  return true;
}

std::vector<PlannedView> plan_views(const common::Workstation& ws, const PandaKinematics& kin,
                                    const ViewPlanSettings& s, std::string* why) {
  std::vector<PlannedView> out;
  const Eigen::Vector3d look = ws.observe_look_at;
  const Eigen::Vector3d eye0 = ws.observe_camera_position;
  auto first = reach(ws, kin, s, common::look_at(eye0, look));
  if (!first) {
    if (why) *why = "the observation pose is not reachable clear of the workstation";
    return out;
  }
  const Eigen::Vector3d d0 = eye0 - look;
  first->elevation_deg = std::atan2(d0.z(), d0.head<2>().norm()) / kDeg;
  first->azimuth_deg = 0.0;
  out.push_back(*first);
  if (s.views <= 1) return out;
  // Azimuth measured from the observation pose's side of the pot.
  const double az0 = std::atan2(d0.y(), d0.x());
  const double dist = d0.norm();
  std::vector<PlannedView> cands;
  for (const double el : s.elevations_deg) {
    for (double az = -s.max_azimuth_deg; az <= s.max_azimuth_deg + 1e-9; az += s.azimuth_step_deg) {
      if (std::abs(az) < 1e-9 && std::abs(el - out[0].elevation_deg) < 5.0) continue;
      const double a = az0 + az * kDeg, e = el * kDeg;
      const Eigen::Vector3d eye =
          look + dist * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a),
                                        std::sin(e));
      auto v = reach(ws, kin, s, common::look_at(eye, look));
      if (!v) continue;
      v->azimuth_deg = az;
      v->elevation_deg = el;
      cands.push_back(*v);
    }
  }
  auto dir = [&](const PlannedView& v) {
    return (v.T_base_camera.translation() - look).normalized();
  };
  // The arm goes 0 -> 1 -> ... -> K-1 by joint moves and back to the observation pose: a
  // candidate is taken only when the move to it from the last chosen view and the move from
  // it back to the observation pose stay clear of the workstation.
  while (static_cast<int>(out.size()) < s.views && !cands.empty()) {
    std::size_t best = cands.size();
    double best_sep = -1.0;
    for (std::size_t i = 0; i < cands.size(); ++i) {
      if (!move_clear(ws, kin, s, out.back().q, cands[i].q) ||
          !move_clear(ws, kin, s, cands[i].q, out.front().q)) {
        continue;
      }
      double sep = std::numeric_limits<double>::infinity();
      for (const auto& o : out) sep = std::min(sep, std::acos(std::clamp(dir(cands[i]).dot(dir(o)), -1.0, 1.0)));
      if (sep > best_sep + 1e-9) {
        best_sep = sep;
        best = i;
      }
    }
    if (best == cands.size()) break;  // no candidate left that the arm can move to clear
    out.push_back(cands[best]);
    cands.erase(cands.begin() + static_cast<std::ptrdiff_t>(best));
  }
  return out;
}

}  // namespace iwm::arm
