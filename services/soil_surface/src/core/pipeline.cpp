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
/// A cropped point of a view other than the first: no pixel in the first view's image.
constexpr std::uint32_t kNoPixel = 0xffffffffu;
std::vector<std::uint32_t> first_view(const std::vector<std::uint32_t>& pixels) {
  std::vector<std::uint32_t> out;
  out.reserve(pixels.size());
  for (const auto p : pixels) {
    if (p != kNoPixel) out.push_back(p);
  }
  return out;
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
  return detect(std::vector<ViewInput>{ViewInput{cloud, T, rgb}}, pot);
}

Detection SoilSurfacePipeline::detect(const std::vector<ViewInput>& views, const PotContext& pot,
                                      const PointFilter& keep) const {
  Detection d;
  const auto t_start = Clock::now();
  auto finish = [&](Status st, std::string reason) {
    d.status = st;
    d.reason = std::move(reason);
    d.timings.push_back({"total", ms_since(t_start)});
    return d;
  };
  if (views.empty()) return finish(Status::BadInput, "no view");
  if (views.size() > 255) return finish(Status::BadInput, "more than 255 views");
  for (std::size_t v = 0; v < views.size(); ++v) {
    d.input_points += views[v].cloud.points();
    const std::string which = views.size() == 1 ? "" : " (view " + std::to_string(v) + ")";
    if (const auto err = views[v].cloud.check(); !err.empty()) {
      return finish(Status::BadInput, err + which);
    }
    if (!is_rigid(views[v].T_base_camera.matrix())) {
      return finish(Status::BadInput, "camera pose is not a finite rigid transform" + which);
    }
  }
  if (!std::isfinite(pot.table_z) || !(pot.pot_height_m > 0.0) || pot.pot_height_m > 2.0 ||
      !std::isfinite(pot.pot_top_diameter_m) || pot.pot_top_diameter_m < 0.0) {
    return finish(Status::BadInput, "pot context (table z, pot height, diameter) out of range");
  }
  const CloudView& cloud = views.front().cloud;
  const Eigen::Isometry3d& T = views.front().T_base_camera;
  const RgbView* rgb = views.front().rgb;

  auto t = Clock::now();
  CropSettings cs = s_.crop;
  cs.table_z = pot.table_z;
  cs.pot_height_m = pot.pot_height_m;
  // The union of the views' crops; pixels index the first view's image (others: kNoPixel).
  CroppedCloud cropped;
  std::vector<std::uint8_t> point_view;
  for (std::size_t v = 0; v < views.size(); ++v) {
    CroppedCloud c = CropFilter(cs).apply(views[v].cloud, views[v].T_base_camera);
    cropped.finite_points += c.finite_points;
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      if (keep && !keep(c.points[i])) continue;
      cropped.points.push_back(c.points[i]);
      cropped.pixels.push_back(v == 0 ? c.pixels[i] : kNoPixel);
      point_view.push_back(static_cast<std::uint8_t>(v));
    }
  }
  d.timings.push_back({"transform_crop", ms_since(t)});
  d.finite_points = cropped.finite_points;
  d.cropped_points = cropped.points.size();
  if (cropped.finite_points == 0) return finish(Status::NoPoints, "every point is NaN");
  if (cropped.points.size() < 3) {
    return finish(Status::NoPoints, "no points in the reach box and the table-to-pot-top band");
  }

  {
    // The octree's keys hold 2^20 voxels per axis at most before they alias; the crop bounds
    // the box, this says so when a configuration does not.
    Eigen::Vector3f lo = cropped.points.front(), hi = lo;
    for (const auto& p : cropped.points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double span = (hi - lo).maxCoeff();
    if (s_.octree.enabled && span / s_.octree.resolution_m > double(1u << 20)) {
      return finish(Status::BadInput, "cropped cloud spans " + std::to_string(span) +
                                          " m: more than the octree's 2^20 voxels per axis");
    }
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
  const double z_floor = pot.table_z + s_.crop.table_margin_m;
  double bins_ms = 0.0, ransac_ms = 0.0, estimate_ms = 0.0, target_ms = 0.0;

  struct Layer {
    BinResult bins;
    PlaneFit plane;
    Points band;
  };
  // Points (filtered) more than 1.5 cm under `plane` near the centre of its inliers, and the
  // number of inliers in `band`: many points under the plane inside the pot mean that the plane
  // is not the lowest surface there.
  auto under = [&](const PlaneFit& pl, const Points& band) -> std::pair<std::size_t, std::size_t> {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    std::size_t n_in = 0;
    for (const auto& p : band) {
      if (std::abs(plane_distance(pl.coeffs, p.cast<double>())) > thr) continue;
      c += Eigen::Vector2d(p.x(), p.y());
      ++n_in;
    }
    if (n_in == 0) return {0, 0};
    c /= static_cast<double>(n_in);
    const double r2 = 0.4 * r_exp * 0.4 * r_exp;  // clear of the pot's outer wall
    std::size_t below = 0;
    for (const auto& p : filtered.points) {
      const double dx = p.x() - c.x(), dy = p.y() - c.y();
      if (dx * dx + dy * dy < r2 && p.z() > z_floor &&
          plane_distance(pl.coeffs, p.cast<double>()) < -0.015) {
        ++below;
      }
    }
    return {below, n_in};
  };
  auto layer_under = [&](const Layer& l) {
    const auto [below, n_in] = under(l.plane, l.band);
    return n_in > 0 && below >= std::max<std::size_t>(30, n_in / 5);
  };
  // Eq. 2-3 and RANSAC on the points below z_cut; with prefer_lowest, again below a plane that
  // has a layer under it (up to 3 times; a retry must find a level plane with enough support,
  // else the earlier one stands).
  auto choose_layer = [&](float z_cut) {
    Layer cur;
    std::optional<Layer> previous;
    Points below_cut;
    for (int attempt = 0;; ++attempt) {
      const Points* input = bin_input;
      if (std::isfinite(z_cut)) {
        below_cut.clear();
        for (const auto& p : *bin_input) {
          if (p.z() < z_cut) below_cut.push_back(p);
        }
        input = &below_cut;
      }
      auto t0 = Clock::now();
      cur.bins = BinSegmentation(s_.bins).apply(*input);
      bins_ms += ms_since(t0);
      cur.band.clear();
      for (const auto& p : filtered.points) {
        if (p.z() > cur.bins.z_lo && p.z() < cur.bins.z_hi && p.z() < z_cut) cur.band.push_back(p);
      }
      bool ok = cur.bins.points.size() >= 3 && cur.band.size() >= 3;
      if (ok) {
        t0 = Clock::now();
        cur.plane = PlaneFitter(s_.plane).fit(cur.band);
        ransac_ms += ms_since(t0);
        ok = cur.plane.found;
        if (ok && previous) {
          ok = cur.plane.tilt_deg <= s_.plane.max_tilt_deg &&
               cur.plane.inliers.size() >= s_.plane.min_inliers;
        }
      } else {
        cur.plane = PlaneFit{};
      }
      if (!ok) {
        if (previous) cur = std::move(*previous);
        break;
      }
      if (!s_.bins.prefer_lowest || attempt >= 3 || !layer_under(cur)) break;
      float zmin = INFINITY;
      for (const auto& p : cur.band) {
        if (std::abs(plane_distance(cur.plane.coeffs, p.cast<double>())) <= thr) {
          zmin = std::min(zmin, p.z());
        }
      }
      previous = cur;
      z_cut = zmin - 0.01f;
    }
    return cur;
  };

  const bool rgb_ok = rgb != nullptr && rgb->width == cloud.width && rgb->height == cloud.height &&
                      rgb->check().empty();
  // One layer through the estimators; empty verdict when the plane passes the checks that it
  // is this pot's soil, else why not.
  struct Candidate {
    Layer layer;
    Points inliers, soil, soil_filtered;
    std::vector<std::uint32_t> soil_pixels;  ///< kNoPixel: not of the first view
    std::vector<std::uint8_t> soil_views;
    SurfaceEstimate paper, improved;
    std::string verdict;
  };
  // Of the filtered plane points within the rim estimate's soil radius, the fraction within
  // 0.6 of it (about 0.36 for a fully seen disk, 0 for a ring); 1 when there is no estimate.
  auto inner_fraction = [](const Candidate& c) {
    if (!c.improved.valid || !(c.improved.soil_radius_m > 0.0)) return 1.0;
    const double r = c.improved.soil_radius_m, r_in = 0.6 * r;
    std::size_t all = 0, inner = 0;
    for (const auto& p : c.soil_filtered) {
      const double dist =
          std::hypot(p.x() - c.improved.center.x(), p.y() - c.improved.center.y());
      all += dist <= r;
      inner += dist <= r_in;
    }
    return all == 0 ? 0.0 : static_cast<double>(inner) / static_cast<double>(all);
  };
  auto evaluate = [&](Layer layer) {
    Candidate c;
    c.layer = std::move(layer);
    const PlaneFit& plane = c.layer.plane;
    const auto t0 = Clock::now();
    for (const auto& p : c.layer.bins.points) {
      if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr) c.inliers.push_back(p);
    }
    // Full-resolution soil: cropped points on the plane (appearance pixels).
    for (std::size_t i = 0; i < cropped.points.size(); ++i) {
      if (std::abs(plane_distance(plane.coeffs, cropped.points[i].cast<double>())) <= thr) {
        c.soil.push_back(cropped.points[i]);
        c.soil_pixels.push_back(cropped.pixels[i]);
        c.soil_views.push_back(point_view[i]);
      }
    }
    // Soil for the disk boundary: octree output (flying and isolated points removed).
    for (const auto& p : filtered.points) {
      if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr)
        c.soil_filtered.push_back(p);
    }
    c.paper = paper_estimate(c.inliers);
    Eigen::Vector2d hint = pot.expected_center;
    if (!hint.allFinite()) {
      // Where the optical axis meets the soil plane: the camera is aimed at the container.
      const Eigen::Vector3d o = T.translation(), a = T.linear().col(2);
      const double den = plane.coeffs.head<3>().dot(a);
      if (std::abs(den) > 1e-6) {
        const double sc = -(plane.coeffs.head<3>().dot(o) + plane.coeffs[3]) / den;
        if (sc > 0.0) hint = (o + sc * a).head<2>();
      }
    }
    c.improved =
        RimEstimator(s_.rim).estimate(cropped.points, c.soil_filtered, plane.coeffs, pot, hint);
    estimate_ms += ms_since(t0);
    // Is it this pot's soil? (beyond the paper; reported as status `ambiguous` when not)
    if (layer_under(c.layer)) {
      c.verdict =
          "a layer of points lies more than 1.5 cm under the fitted plane (leaves over "
          "the soil?)";
    } else if (c.improved.valid && c.improved.rim_radius_m > 0.0 &&
               c.improved.soil_radius_m <
                   s_.rim.min_soil_radius_fraction * c.improved.rim_radius_m) {
      std::ostringstream os;
      os.precision(3);
      os << "the plane's soil disk (r " << 1e3 * c.improved.soil_radius_m << " mm) is under "
         << s_.rim.min_soil_radius_fraction << " of the rim radius ("
         << 1e3 * c.improved.rim_radius_m << " mm): not the soil surface";
      c.verdict = os.str();
    } else if (const double f = inner_fraction(c);
               c.improved.valid && f < s_.rim.min_inner_fraction) {
      std::ostringstream os;
      os.precision(2);
      os << "only " << f * 100.0 << " % of the plane's points lie in the inner 0.6 of its soil "
         << "disk: a ring (the pot wall), not the soil";
      c.verdict = os.str();
    } else if (const double g =
                   rgb_ok ? AppearanceExtractor(s_.appearance).green_fraction(*rgb, first_view(c.soil_pixels))
                          : 0.0;
               g > s_.appearance.max_green_fraction) {
      std::ostringstream os;
      os.precision(2);
      os << g * 100.0 << " % of the plane's pixels are green: a layer of leaves, not the soil";
      c.verdict = os.str();
    } else if (!c.improved.valid && s_.method == "rim") {
      // The paper's median stands in; it must at least lie where the camera looks.
      if (!hint.allFinite() || !c.paper.valid ||
          (c.paper.center.head<2>() - hint).norm() > 0.5 * r_exp) {
        c.verdict = "rim not found (" + c.improved.target_reason +
                    ") and the median of the plane is not where the pot is expected";
      }
    }
    return c;
  };

  Candidate cand = evaluate(choose_layer(INFINITY));
  if (cand.layer.plane.found && !cand.verdict.empty() && s_.bins.prefer_lowest) {
    // Look for the soil further down once or twice before giving up.
    std::optional<Candidate> lower;
    Candidate probe = cand;
    for (int k = 0; k < 2 && !probe.verdict.empty(); ++k) {
      float zmin = INFINITY;
      for (const auto& p : probe.inliers) zmin = std::min(zmin, p.z());
      if (!std::isfinite(zmin)) break;
      Layer l = choose_layer(zmin - 0.01f);
      if (!l.plane.found || l.plane.tilt_deg > s_.plane.max_tilt_deg ||
          l.plane.inliers.size() < s_.plane.min_inliers) {
        break;
      }
      probe = evaluate(std::move(l));
      if (probe.verdict.empty()) lower = probe;
    }
    if (lower) cand = std::move(*lower);
  }

  const BinResult& bins = cand.layer.bins;
  const PlaneFit& plane = cand.layer.plane;
  d.timings.push_back({"bins", bins_ms});
  d.timings.push_back({"ransac", ransac_ms});
  d.bins = bins.history;
  d.segmented_points = cand.layer.band.size();
  if (bins.points.size() < 3 || cand.layer.band.size() < 3) {
    return finish(Status::NoPoints, "bin segmentation left no points");
  }
  if (!plane.found) return finish(Status::NoPlane, "RANSAC found no plane");
  d.plane = plane.coeffs;
  d.residual_m = plane.residual_rms_m;
  d.tilt_deg = plane.tilt_deg;
  d.inliers = cand.inliers.size();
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
  d.paper = std::move(cand.paper);
  d.improved = std::move(cand.improved);
  d.timings.push_back({"estimate", estimate_ms});

  t = Clock::now();
  const TargetPlanner planner(s_.target);
  // Obstacles from the octree output: flying pixels between a leaf and the soil are gone.
  planner.plan(d.paper, plane.coeffs, filtered.points, cand.soil);
  if (d.improved.valid) planner.plan(d.improved, plane.coeffs, filtered.points, cand.soil);
  target_ms += ms_since(t);
  d.timings.push_back({"target", target_ms});

  const SurfaceEstimate& chosen = (s_.method == "rim" && d.improved.valid) ? d.improved : d.paper;
  d.method = chosen.method;
  d.center = chosen.center;
  d.g_min = chosen.g_min;
  d.target = chosen.target;
  const Points& soil = cand.soil;
  const std::vector<std::uint32_t>& soil_pixels = cand.soil_pixels;
  d.soil_points = cand.soil;
  d.soil_views = cand.soil_views;

  if (rgb != nullptr) {
    t = Clock::now();
    if (rgb->width == cloud.width && rgb->height == cloud.height && rgb->check().empty()) {
      std::vector<std::uint32_t> px;
      if (chosen.soil_radius_m > 0.0) {
        const double r2 = chosen.soil_radius_m * chosen.soil_radius_m;
        for (std::size_t i = 0; i < soil.size(); ++i) {
          const double dx = soil[i].x() - chosen.center.x(), dy = soil[i].y() - chosen.center.y();
          if (dx * dx + dy * dy <= r2 && soil_pixels[i] != kNoPixel) px.push_back(soil_pixels[i]);
        }
      } else {
        px = first_view(soil_pixels);
      }
      const AppearanceExtractor appearance(s_.appearance);
      d.appearance = appearance.compute(*rgb, px);
      // The white reference label: over the rim on the camera's side (its top and band).
      const double r_pot = chosen.rim_radius_m > 0.0 ? chosen.rim_radius_m : r_exp;
      const double z_top = pot.table_z + pot.pot_height_m;
      std::vector<std::uint32_t> ref_px;
      for (std::size_t i = 0; i < cropped.points.size(); ++i) {
        const auto& p = cropped.points[i];
        if (p.z() > z_top + 0.005 || p.z() < z_top - 0.03) continue;
        const double dx = p.x() - chosen.center.x(), dy = p.y() - chosen.center.y();
        const double r = std::hypot(dx, dy);
        if (r < 0.8 * r_pot || r > r_pot + 0.02 || dy > -0.5 * r) continue;
        if (cropped.pixels[i] != kNoPixel) ref_px.push_back(cropped.pixels[i]);
      }
      d.appearance.reference_lightness = appearance.reference_lightness(*rgb, ref_px);
      d.appearance_pixels = std::move(px);
      d.reference_pixels = std::move(ref_px);
    }
    d.timings.push_back({"appearance", ms_since(t)});
  }
  if (!cand.verdict.empty()) {
    for (auto* e : {&d.paper, &d.improved}) {
      e->target_safe = false;
      e->target_reason = "ambiguous: " + cand.verdict;
    }
    return finish(Status::Ambiguous, cand.verdict);
  }
  if (!chosen.target_safe) return finish(Status::NoSafeTarget, chosen.target_reason);
  return finish(Status::Ok, "");
}

}  // namespace iwm::soil_surface
