#include "iwm/soil_surface/pipeline.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>
#include <tuple>

namespace iwm::soil_surface {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

bool is_rigid(const Eigen::Matrix4d& T, double tol) {
  if (!T.allFinite()) return false;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  if (std::abs(R.determinant() - 1.0) > tol) return false;
  return std::abs(T(3, 0)) <= tol && std::abs(T(3, 1)) <= tol && std::abs(T(3, 2)) <= tol &&
         std::abs(T(3, 3) - 1.0) <= tol;
}

SoilSurfacePipeline::SoilSurfacePipeline(PipelineSettings s) : s_(std::move(s)) {
  warm_up_colour_conversion();
}

Detection SoilSurfacePipeline::detect(const CloudView& cloud, const Eigen::Isometry3d& T,
                                      const PotContext& pot, const RgbView* rgb) const {
  Detection d;
  const auto t_start = Clock::now();
  d.input_points = cloud.points();
  auto finish = [&](Status st, std::string reason) {
    d.status = st;
    d.reason = std::move(reason);
    d.timings.push_back({"total", ms_since(t_start)});
    return d;
  };
  if (const auto err = cloud.check(); !err.empty()) return finish(Status::BadInput, err);
  if (!is_rigid(T.matrix())) {
    return finish(Status::BadInput, "camera pose is not a finite rigid transform");
  }
  if (!std::isfinite(pot.table_z) || !(pot.pot_height_m > 0.0) || pot.pot_height_m > 2.0 ||
      !std::isfinite(pot.pot_top_diameter_m) || pot.pot_top_diameter_m < 0.0) {
    return finish(Status::BadInput, "pot context (table z, pot height, diameter) out of range");
  }

  auto t = Clock::now();
  CropSettings cs = s_.crop;
  cs.table_z = pot.table_z;
  cs.pot_height_m = pot.pot_height_m;
  const CroppedCloud cropped = CropFilter(cs).apply(cloud, T);
  d.timings.push_back({"transform_crop", ms_since(t)});
  d.finite_points = cropped.finite_points;
  d.cropped_points = cropped.points.size();
  if (cropped.finite_points == 0) return finish(Status::NoPoints, "every point is NaN");
  if (cropped.points.size() < 3) {
    return finish(Status::NoPoints, "no points in the reach box and the table-to-pot-top band");
  }

  t = Clock::now();
  const FilteredCloud filtered = OctreeFilter(s_.octree).apply(cropped.points);
  d.timings.push_back({"octree", ms_since(t)});
  d.filtered_points = filtered.points.size();
  if (filtered.points.size() < 3) return finish(Status::NoPoints, "octree filter left no points");

  // Eq. 2-3 on the filtered points at full density (as the paper counts camera points: surfaces
  // facing the camera weigh more than walls seen edge-on); RANSAC on the voxel centroids in
  // the chosen band (fast); inliers are then the full-density points near the plane.
  t = Clock::now();
  const Points* bin_input = &filtered.kept;
  Points below_top;
  if (s_.bins.below_top_m >= 0.0) {
    const float z_max = static_cast<float>(pot.table_z + pot.pot_height_m - s_.bins.below_top_m);
    below_top.reserve(filtered.kept.size());
    for (const auto& p : filtered.kept) {
      if (p.z() < z_max) below_top.push_back(p);
    }
    bin_input = &below_top;
  }
  // Beyond the paper: a plane with a layer of points under it inside the pot is a leaf (or a
  // layer of leaves), not the soil; then segment again below it (bins.prefer_lowest).
  const double r_exp =
      0.5 * (pot.pot_top_diameter_m > 0.0 ? pot.pot_top_diameter_m : s_.rim.expected_diameter_m);
  const double thr = s_.plane.distance_threshold_m;
  BinResult bins;
  PlaneFit plane;
  Points band;
  double bins_ms = 0.0, ransac_ms = 0.0;
  float z_cut = INFINITY;
  std::optional<std::tuple<BinResult, PlaneFit, Points>> previous;
  for (int attempt = 0;; ++attempt) {
    Points input;
    if (attempt == 0) {
      input = *bin_input;
    } else {
      for (const auto& p : *bin_input) {
        if (p.z() < z_cut) input.push_back(p);
      }
    }
    t = Clock::now();
    bins = BinSegmentation(s_.bins).apply(input);
    bins_ms += ms_since(t);
    band.clear();
    for (const auto& p : filtered.points) {
      if (p.z() > bins.z_lo && p.z() < bins.z_hi && p.z() < z_cut) band.push_back(p);
    }
    bool ok = bins.points.size() >= 3 && band.size() >= 3;
    if (ok) {
      t = Clock::now();
      plane = PlaneFitter(s_.plane).fit(band);
      ransac_ms += ms_since(t);
      ok = plane.found;
      // A retry must find a level plane with enough support, else the earlier one stands.
      if (ok && previous) {
        ok =
            plane.tilt_deg <= s_.plane.max_tilt_deg && plane.inliers.size() >= s_.plane.min_inliers;
      }
    }
    if (!ok) {
      if (!previous) break;
      std::tie(bins, plane, band) = std::move(*previous);
      break;
    }
    if (!s_.bins.prefer_lowest || attempt >= 3) break;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    float zmin = INFINITY;
    std::size_t n_in = 0;
    for (const auto& p : band) {
      if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) > thr) continue;
      c += Eigen::Vector2d(p.x(), p.y());
      zmin = std::min(zmin, p.z());
      ++n_in;
    }
    if (n_in == 0) break;
    c /= static_cast<double>(n_in);
    const double r2 = 0.4 * r_exp * 0.4 * r_exp;  // clear of the pot's outer wall
    const double z_floor = pot.table_z + s_.crop.table_margin_m;
    std::size_t below = 0;
    for (const auto& p : filtered.points) {
      const double dx = p.x() - c.x(), dy = p.y() - c.y();
      if (dx * dx + dy * dy < r2 && p.z() > z_floor &&
          plane_distance(plane.coeffs, p.cast<double>()) < -0.015) {
        ++below;
      }
    }
    if (below < std::max<std::size_t>(30, n_in / 5)) break;
    previous.emplace(bins, plane, band);
    z_cut = zmin - 0.01f;
  }
  d.timings.push_back({"bins", bins_ms});
  d.timings.push_back({"ransac", ransac_ms});
  d.bins = bins.history;
  d.segmented_points = band.size();
  if (bins.points.size() < 3 || band.size() < 3) {
    return finish(Status::NoPoints, "bin segmentation left no points");
  }
  if (!plane.found) return finish(Status::NoPlane, "RANSAC found no plane");
  d.plane = plane.coeffs;
  d.residual_m = plane.residual_rms_m;
  d.tilt_deg = plane.tilt_deg;
  Points inliers;
  inliers.reserve(bins.points.size());
  for (const auto& p : bins.points) {
    if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr) inliers.push_back(p);
  }
  d.inliers = inliers.size();
  if (plane.inliers.size() < s_.plane.min_inliers) {
    std::ostringstream os;
    os << plane.inliers.size() << " voxel inliers < " << s_.plane.min_inliers;
    return finish(Status::TooFewInliers, os.str());
  }
  if (plane.tilt_deg > s_.plane.max_tilt_deg) {
    std::ostringstream os;
    os << "plane tilt " << plane.tilt_deg << " deg > " << s_.plane.max_tilt_deg;
    return finish(Status::Tilted, os.str());
  }

  t = Clock::now();
  // Full-resolution soil: cropped points on the plane (appearance pixels).
  Points soil;
  std::vector<std::uint32_t> soil_pixels;
  for (std::size_t i = 0; i < cropped.points.size(); ++i) {
    if (std::abs(plane_distance(plane.coeffs, cropped.points[i].cast<double>())) <= thr) {
      soil.push_back(cropped.points[i]);
      soil_pixels.push_back(cropped.pixels[i]);
    }
  }
  // Soil for the disk boundary: octree output (flying and isolated points removed).
  Points soil_filtered;
  for (const auto& p : filtered.points) {
    if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr) soil_filtered.push_back(p);
  }
  d.paper = paper_estimate(inliers);
  Eigen::Vector2d hint = pot.expected_center;
  if (!hint.allFinite()) {
    // Where the optical axis meets the soil plane: the camera is aimed at the container.
    const Eigen::Vector3d o = T.translation(), a = T.linear().col(2);
    const double den = plane.coeffs.head<3>().dot(a);
    if (std::abs(den) > 1e-6) {
      const double s = -(plane.coeffs.head<3>().dot(o) + plane.coeffs[3]) / den;
      if (s > 0.0) hint = (o + s * a).head<2>();
    }
  }
  d.improved =
      RimEstimator(s_.rim).estimate(cropped.points, soil_filtered, plane.coeffs, pot, hint);
  d.timings.push_back({"estimate", ms_since(t)});

  t = Clock::now();
  const TargetPlanner planner(s_.target);
  // Obstacles from the octree output: flying pixels between a leaf and the soil are gone.
  planner.plan(d.paper, plane.coeffs, filtered.points, soil);
  if (d.improved.valid) planner.plan(d.improved, plane.coeffs, filtered.points, soil);
  d.timings.push_back({"target", ms_since(t)});

  const SurfaceEstimate& chosen = (s_.method == "rim" && d.improved.valid) ? d.improved : d.paper;
  d.method = chosen.method;
  d.center = chosen.center;
  d.g_min = chosen.g_min;
  d.target = chosen.target;

  if (rgb != nullptr) {
    t = Clock::now();
    if (rgb->width == cloud.width && rgb->height == cloud.height && rgb->check().empty()) {
      std::vector<std::uint32_t> px;
      if (chosen.soil_radius_m > 0.0) {
        const double r2 = chosen.soil_radius_m * chosen.soil_radius_m;
        for (std::size_t i = 0; i < soil.size(); ++i) {
          const double dx = soil[i].x() - chosen.center.x(), dy = soil[i].y() - chosen.center.y();
          if (dx * dx + dy * dy <= r2) px.push_back(soil_pixels[i]);
        }
      } else {
        px = soil_pixels;
      }
      d.appearance = AppearanceExtractor(s_.appearance).compute(*rgb, px);
    }
    d.timings.push_back({"appearance", ms_since(t)});
  }
  if (!chosen.target_safe) return finish(Status::NoSafeTarget, chosen.target_reason);
  return finish(Status::Ok, "");
}

}  // namespace iwm::soil_surface
