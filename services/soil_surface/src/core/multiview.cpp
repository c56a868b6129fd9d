#include "iwm/soil_surface/multiview.hpp"

#include <chrono>
#include <cmath>
#include <unordered_set>

namespace iwm::soil_surface {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

MultiViewPerception::MultiViewPerception(PipelineSettings pipeline, MultiViewSettings s)
    : pipeline_(std::move(pipeline)), s_(s) {}

double MultiViewPerception::disk_seen_fraction(const std::vector<Eigen::Vector3f>& pts,
                                               const std::vector<std::uint8_t>& views, int view,
                                               const Eigen::Vector2d& center, double radius,
                                               double cell_m) {
  if (!(radius > 0.0) || !(cell_m > 0.0) || !center.allFinite()) return 0.0;
  const int n = static_cast<int>(std::ceil(radius / cell_m));
  const long side = 2L * n + 1;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(side * side), 0);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    if (view >= 0 && (k >= views.size() || views[k] != view)) continue;
    const int i = static_cast<int>(std::floor((pts[k].x() - center.x()) / cell_m + 0.5));
    const int j = static_cast<int>(std::floor((pts[k].y() - center.y()) / cell_m + 0.5));
    if (std::abs(i) > n || std::abs(j) > n) continue;
    seen[static_cast<std::size_t>((i + n) * side + (j + n))] = 1;
  }
  std::size_t disk = 0, hit = 0;
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      if ((static_cast<double>(i) * i + static_cast<double>(j) * j) * cell_m * cell_m >
          radius * radius) {
        continue;
      }
      ++disk;
      hit += seen[static_cast<std::size_t>((i + n) * side + (j + n))];
    }
  }
  return disk == 0 ? 0.0 : static_cast<double>(hit) / static_cast<double>(disk);
}

MultiViewDetection MultiViewPerception::detect(const std::vector<ViewInput>& views,
                                               const PotContext& pot) const {
  MultiViewDetection out;
  const auto t_start = Clock::now();
  auto done = [&]() -> MultiViewDetection& {
    out.timings.push_back({"total", ms_since(t_start)});
    return out;
  };
  const Eigen::Vector2d c2 =
      pot.expected_center.allFinite() ? pot.expected_center : pipeline_.settings().crop.pot_center;
  const bool use_map = s_.occupancy.enabled;
  const double r_exp =
      0.5 * (pot.pot_top_diameter_m > 0.0 ? pot.pot_top_diameter_m
                                          : pipeline_.settings().rim.expected_diameter_m);
  std::shared_ptr<OccupancyMap> map;
  if (use_map && std::isfinite(pot.table_z) && c2.allFinite()) {
    auto t = Clock::now();
    map = std::make_shared<OccupancyMap>(s_.occupancy,
                                         Eigen::Vector3d(c2.x(), c2.y(), pot.table_z), r_exp,
                                         pot.table_z + pot.pot_height_m);
    for (const auto& v : views) {
      ViewReport r;
      // A view the pipeline will refuse (bad layout, pose) is not inserted either.
      if (v.cloud.check().empty() && is_rigid(v.T_base_camera.matrix())) {
        r.insert = map->insert(v.cloud, v.T_base_camera);
        r.points = r.insert.points;
      }
      out.views.push_back(r);
    }
    out.timings.push_back({"occupancy_insert", ms_since(t)});
    t = Clock::now();
    map->finish();
    out.timings.push_back({"occupancy_finish", ms_since(t)});
  } else {
    out.views.resize(views.size());
  }

  auto t = Clock::now();
  PointFilter keep;
  if (map && s_.carve && views.size() > 1) {
    const OccupancyMap* m = map.get();
    keep = [m](const Eigen::Vector3f& p) { return m->cell(p) != OccupancyMap::Cell::Free; };
  }
  out.detection = pipeline_.detect(views, pot, keep);
  out.timings.push_back({"detect", ms_since(t)});
  out.map = map;
  Detection& d = out.detection;
  const bool surface = d.plane.head<3>().norm() > 0.5 && d.center.allFinite();
  if (!surface) return done();

  const SurfaceEstimate& chosen = d.method == "rim" ? d.improved : d.paper;
  const double disk_r = chosen.soil_radius_m > 0.0 ? chosen.soil_radius_m : 0.85 * r_exp;
  const Eigen::Vector2d disk_c = d.center.head<2>();
  for (std::size_t v = 0; v < out.views.size(); ++v) {
    out.views[v].soil_seen_frac = disk_seen_fraction(d.soil_points, d.soil_views,
                                                     static_cast<int>(v), disk_c, disk_r,
                                                     s_.seen_cell_m);
  }
  out.soil_seen_frac =
      disk_seen_fraction(d.soil_points, d.soil_views, -1, disk_c, disk_r, s_.seen_cell_m);
  if (!map) return done();

  t = Clock::now();
  // The single-view planner's target is the preferred one (near g_min, as the paper's); when
  // it has none, the point it starts from.
  Eigen::Vector3d preferred = d.target;
  if (!preferred.allFinite() && d.g_min.allFinite()) {
    preferred = d.g_min + Eigen::Vector3d(0.0, pipeline_.settings().target.offset_m, 0.0);
  }
  out.path = map->plan_path(d.plane, disk_c, disk_r, preferred, d.soil_points);
  out.timings.push_back({"path", ms_since(t)});
  const bool map_decides = views.size() > 1 || s_.single_view_uses_map;
  if (map_decides && (d.status == Status::Ok || d.status == Status::NoSafeTarget)) {
    if (out.path.found) {
      d.target = out.path.target;
      d.status = Status::Ok;
      d.reason.clear();
      out.clearance_m = out.path.clearance_m;
      d.approach_yaw_rad = out.path.yaw_rad;
    } else {
      d.status = Status::NoClearPath;
      d.reason = out.path.reason;
      out.clearance_m = out.path.clearance_m;
    }
  } else {
    out.clearance_m = out.path.preferred_clearance_m;
  }
  t = Clock::now();
  out.canopy = map->canopy(d.plane, disk_c, r_exp, pot.table_z + pot.pot_height_m);
  out.timings.push_back({"canopy", ms_since(t)});
  return done();
}

}  // namespace iwm::soil_surface
