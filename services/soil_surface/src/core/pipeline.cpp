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

namespace {

/// A stage that ends the detection: its status and why.
struct Stop {
  Status status;
  std::string reason;
};
using Step = std::optional<Stop>;

/// Eq. 2-3's band and the RANSAC plane in it, with the band's points.
struct Layer {
  BinResult bins;
  PlaneFit plane;
  Points band;
};

/// One layer through the estimators, with the verdict whether it is this pot's soil (empty:
/// it is; else why not).
struct Candidate {
  Layer layer;
  Points inliers, soil, soil_filtered;
  std::vector<std::uint32_t> soil_pixels;  ///< kNoPixel: not of the first view
  std::vector<std::uint8_t> soil_views;
  SurfaceEstimate paper, improved;
  std::string verdict;
};

/// One call of SoilSurfacePipeline::detect: the stages in the order detect() runs them, and
/// what they hand on to each other.
class Detector {
 public:
  Detector(const PipelineSettings& s, const std::vector<ViewInput>& views, const PotContext& pot)
      : s_(s), views_(views), pot_(pot), start_(Clock::now()) {}

  Detection detect(const PointFilter& keep) {
    if (auto stop = check_inputs()) return finish(std::move(*stop));
    if (auto stop = crop(keep)) return finish(std::move(*stop));
    if (auto stop = filter()) return finish(std::move(*stop));
    prepare_segmentation();
    const Candidate cand = find_soil();
    if (auto stop = accept_plane(cand)) return finish(std::move(*stop));
    const SurfaceEstimate& chosen = plan_targets(cand);
    appearance(cand, chosen);
    if (!cand.verdict.empty()) {
      for (auto* e : {&d_.paper, &d_.improved}) {
        e->target_safe = false;
        e->target_reason = "ambiguous: " + cand.verdict;
      }
      return finish({Status::Ambiguous, cand.verdict});
    }
    if (!chosen.target_safe) return finish({Status::NoSafeTarget, chosen.target_reason});
    return finish({Status::Ok, ""});
  }

 private:
  Detection finish(Stop stop) {
    d_.status = stop.status;
    d_.reason = std::move(stop.reason);
    d_.timings.push_back({"total", ms_since(start_)});
    return std::move(d_);
  }

  const CloudView& first_cloud() const { return views_.front().cloud; }
  const RgbView* first_rgb() const { return views_.front().rgb; }

  /// Every view's cloud and pose, and the pot context.
  Step check_inputs() {
    if (views_.empty()) return Stop{Status::BadInput, "no view"};
    if (views_.size() > 255) return Stop{Status::BadInput, "more than 255 views"};
    for (std::size_t v = 0; v < views_.size(); ++v) {
      d_.input_points += views_[v].cloud.points();
      const std::string which = views_.size() == 1 ? "" : " (view " + std::to_string(v) + ")";
      if (const auto err = views_[v].cloud.check(); !err.empty()) {
        return Stop{Status::BadInput, err + which};
      }
      if (!is_rigid(views_[v].T_base_camera.matrix())) {
        return Stop{Status::BadInput, "camera pose is not a finite rigid transform" + which};
      }
    }
    if (!std::isfinite(pot_.table_z) || !(pot_.pot_height_m > 0.0) || pot_.pot_height_m > 2.0 ||
        !std::isfinite(pot_.pot_top_diameter_m) || pot_.pot_top_diameter_m < 0.0) {
      return Stop{Status::BadInput, "pot context (table z, pot height, diameter) out of range"};
    }
    return std::nullopt;
  }

  /// The union of the views' crops; pixels index the first view's image (others: kNoPixel).
  Step crop(const PointFilter& keep) {
    const auto t = Clock::now();
    CropSettings cs = s_.crop;
    cs.table_z = pot_.table_z;
    cs.pot_height_m = pot_.pot_height_m;
    for (std::size_t v = 0; v < views_.size(); ++v) {
      CroppedCloud c = CropFilter(cs).apply(views_[v].cloud, views_[v].T_base_camera);
      cropped_.finite_points += c.finite_points;
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        if (keep && !keep(c.points[i])) continue;
        cropped_.points.push_back(c.points[i]);
        cropped_.pixels.push_back(v == 0 ? c.pixels[i] : kNoPixel);
        point_view_.push_back(static_cast<std::uint8_t>(v));
      }
    }
    d_.timings.push_back({"transform_crop", ms_since(t)});
    d_.finite_points = cropped_.finite_points;
    d_.cropped_points = cropped_.points.size();
    if (cropped_.finite_points == 0) return Stop{Status::NoPoints, "every point is NaN"};
    if (cropped_.points.size() < 3) {
      return Stop{Status::NoPoints, "no points in the reach box and the table-to-pot-top band"};
    }
    return std::nullopt;
  }

  /// The octree filter (flying and isolated points out).
  Step filter() {
    {
      // The octree's keys hold 2^20 voxels per axis at most before they alias; the crop bounds
      // the box, this says so when a configuration does not.
      Eigen::Vector3f lo = cropped_.points.front(), hi = lo;
      for (const auto& p : cropped_.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const double span = (hi - lo).maxCoeff();
      if (s_.octree.enabled && span / s_.octree.resolution_m > double(1u << 20)) {
        return Stop{Status::BadInput, "cropped cloud spans " + std::to_string(span) +
                                          " m: more than the octree's 2^20 voxels per axis"};
      }
    }
    const auto t = Clock::now();
    filtered_ = OctreeFilter(s_.octree).apply(cropped_.points);
    d_.timings.push_back({"octree", ms_since(t)});
    d_.filtered_points = filtered_.points.size();
    if (filtered_.points.size() < 3) return Stop{Status::NoPoints, "octree filter left no points"};
    return std::nullopt;
  }

  /// Eq. 2-3 on the filtered points at full density (as the paper counts camera points:
  /// surfaces facing the camera weigh more than walls seen edge-on); RANSAC on the voxel
  /// centroids in the chosen band (fast); inliers are then the full-density points near the
  /// plane.
  void prepare_segmentation() {
    bin_input_ = &filtered_.kept;
    if (s_.bins.below_top_m >= 0.0) {
      const float z_max =
          static_cast<float>(pot_.table_z + pot_.pot_height_m - s_.bins.below_top_m);
      below_top_.reserve(filtered_.kept.size());
      for (const auto& p : filtered_.kept) {
        if (p.z() < z_max) below_top_.push_back(p);
      }
      bin_input_ = &below_top_;
    }
    r_exp_ = 0.5 * (pot_.pot_top_diameter_m > 0.0 ? pot_.pot_top_diameter_m
                                                   : s_.rim.expected_diameter_m);
    thr_ = s_.plane.distance_threshold_m;
    z_floor_ = pot_.table_z + s_.crop.table_margin_m;
    const RgbView* rgb = first_rgb();
    rgb_ok_ = rgb != nullptr && rgb->width == first_cloud().width &&
              rgb->height == first_cloud().height && rgb->check().empty();
  }

  /// Points (filtered) more than 1.5 cm under `plane` near the centre of its inliers, and the
  /// number of inliers in `band`: many points under the plane inside the pot mean that the
  /// plane is not the lowest surface there.
  std::pair<std::size_t, std::size_t> under(const PlaneFit& pl, const Points& band) const {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    std::size_t n_in = 0;
    for (const auto& p : band) {
      if (std::abs(plane_distance(pl.coeffs, p.cast<double>())) > thr_) continue;
      c += Eigen::Vector2d(p.x(), p.y());
      ++n_in;
    }
    if (n_in == 0) return {0, 0};
    c /= static_cast<double>(n_in);
    const double r2 = 0.4 * r_exp_ * 0.4 * r_exp_;  // clear of the pot's outer wall
    std::size_t below = 0;
    for (const auto& p : filtered_.points) {
      const double dx = p.x() - c.x(), dy = p.y() - c.y();
      if (dx * dx + dy * dy < r2 && p.z() > z_floor_ &&
          plane_distance(pl.coeffs, p.cast<double>()) < -0.015) {
        ++below;
      }
    }
    return {below, n_in};
  }

  /// Beyond the paper: a plane with a layer of points under it inside the pot is a leaf (or a
  /// layer of leaves), not the soil.
  bool layer_under(const Layer& l) const {
    const auto [below, n_in] = under(l.plane, l.band);
    return n_in > 0 && below >= std::max<std::size_t>(30, n_in / 5);
  }

  /// Eq. 2-3 and RANSAC on the points below z_cut; with bins.prefer_lowest, again below a
  /// plane that has a layer under it (up to 3 times; a retry must find a level plane with
  /// enough support, else the earlier one stands).
  Layer choose_layer(float z_cut) {
    Layer cur;
    std::optional<Layer> previous;
    Points below_cut;
    for (int attempt = 0;; ++attempt) {
      const Points* input = bin_input_;
      if (std::isfinite(z_cut)) {
        below_cut.clear();
        for (const auto& p : *bin_input_) {
          if (p.z() < z_cut) below_cut.push_back(p);
        }
        input = &below_cut;
      }
      auto t0 = Clock::now();
      cur.bins = BinSegmentation(s_.bins).apply(*input);
      bins_ms_ += ms_since(t0);
      cur.band.clear();
      for (const auto& p : filtered_.points) {
        if (p.z() > cur.bins.z_lo && p.z() < cur.bins.z_hi && p.z() < z_cut) cur.band.push_back(p);
      }
      bool ok = cur.bins.points.size() >= 3 && cur.band.size() >= 3;
      if (ok) {
        t0 = Clock::now();
        cur.plane = PlaneFitter(s_.plane).fit(cur.band);
        ransac_ms_ += ms_since(t0);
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
        if (std::abs(plane_distance(cur.plane.coeffs, p.cast<double>())) <= thr_) {
          zmin = std::min(zmin, p.z());
        }
      }
      previous = cur;
      z_cut = zmin - 0.01f;
    }
    return cur;
  }

  /// Of the filtered plane points within the rim estimate's soil radius, the fraction within
  /// 0.6 of it (about 0.36 for a fully seen disk, 0 for a ring); 1 when there is no estimate.
  static double inner_fraction(const Candidate& c) {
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
  }

  /// Where the pot is expected (config), else where the first camera's optical axis meets the
  /// plane: the camera is aimed at the container.
  Eigen::Vector2d pot_hint(const PlaneFit& plane) const {
    Eigen::Vector2d hint = pot_.expected_center;
    if (hint.allFinite()) return hint;
    const Eigen::Isometry3d& T = views_.front().T_base_camera;
    const Eigen::Vector3d o = T.translation(), a = T.linear().col(2);
    const double den = plane.coeffs.head<3>().dot(a);
    if (std::abs(den) > 1e-6) {
      const double sc = -(plane.coeffs.head<3>().dot(o) + plane.coeffs[3]) / den;
      if (sc > 0.0) hint = (o + sc * a).head<2>();
    }
    return hint;
  }

  /// Is the candidate this pot's soil? (beyond the paper; reported as status `ambiguous`
  /// when not): empty when it is, else why not.
  std::string verdict(const Candidate& c, const Eigen::Vector2d& hint) const {
    if (layer_under(c.layer)) {
      return "a layer of points lies more than 1.5 cm under the fitted plane (leaves over "
             "the soil?)";
    }
    if (c.improved.valid && c.improved.rim_radius_m > 0.0 &&
        c.improved.soil_radius_m < s_.rim.min_soil_radius_fraction * c.improved.rim_radius_m) {
      std::ostringstream os;
      os.precision(3);
      os << "the plane's soil disk (r " << 1e3 * c.improved.soil_radius_m << " mm) is under "
         << s_.rim.min_soil_radius_fraction << " of the rim radius ("
         << 1e3 * c.improved.rim_radius_m << " mm): not the soil surface";
      return os.str();
    }
    if (const double f = inner_fraction(c); c.improved.valid && f < s_.rim.min_inner_fraction) {
      std::ostringstream os;
      os.precision(2);
      os << "only " << f * 100.0 << " % of the plane's points lie in the inner 0.6 of its soil "
         << "disk: a ring (the pot wall), not the soil";
      return os.str();
    }
    if (const double g = rgb_ok_ ? AppearanceExtractor(s_.appearance)
                                       .green_fraction(*first_rgb(), first_view(c.soil_pixels))
                                 : 0.0;
        g > s_.appearance.max_green_fraction) {
      std::ostringstream os;
      os.precision(2);
      os << g * 100.0 << " % of the plane's pixels are green: a layer of leaves, not the soil";
      return os.str();
    }
    if (!c.improved.valid && s_.method == "rim") {
      // The paper's median stands in; it must at least lie where the camera looks.
      if (!hint.allFinite() || !c.paper.valid ||
          (c.paper.center.head<2>() - hint).norm() > 0.5 * r_exp_) {
        return "rim not found (" + c.improved.target_reason +
               ") and the median of the plane is not where the pot is expected";
      }
    }
    return "";
  }

  /// One layer through the estimators (the paper's and the rim's) and the verdict.
  Candidate evaluate(Layer layer) {
    Candidate c;
    c.layer = std::move(layer);
    const PlaneFit& plane = c.layer.plane;
    const auto t0 = Clock::now();
    for (const auto& p : c.layer.bins.points) {
      if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr_) c.inliers.push_back(p);
    }
    // Full-resolution soil: cropped points on the plane (appearance pixels).
    for (std::size_t i = 0; i < cropped_.points.size(); ++i) {
      if (std::abs(plane_distance(plane.coeffs, cropped_.points[i].cast<double>())) <= thr_) {
        c.soil.push_back(cropped_.points[i]);
        c.soil_pixels.push_back(cropped_.pixels[i]);
        c.soil_views.push_back(point_view_[i]);
      }
    }
    // Soil for the disk boundary: octree output (flying and isolated points removed).
    for (const auto& p : filtered_.points) {
      if (std::abs(plane_distance(plane.coeffs, p.cast<double>())) <= thr_) {
        c.soil_filtered.push_back(p);
      }
    }
    c.paper = paper_estimate(c.inliers);
    const Eigen::Vector2d hint = pot_hint(plane);
    c.improved =
        RimEstimator(s_.rim).estimate(cropped_.points, c.soil_filtered, plane.coeffs, pot_, hint);
    estimate_ms_ += ms_since(t0);
    c.verdict = verdict(c, hint);
    return c;
  }

  /// The first layer; when it is not this pot's soil, look for the soil further down once or
  /// twice before giving up.
  Candidate find_soil() {
    Candidate cand = evaluate(choose_layer(INFINITY));
    if (!cand.layer.plane.found || cand.verdict.empty() || !s_.bins.prefer_lowest) return cand;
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
    return lower ? std::move(*lower) : cand;
  }

  /// The plane into the detection, and its checks: enough support, level enough.
  Step accept_plane(const Candidate& cand) {
    const BinResult& bins = cand.layer.bins;
    const PlaneFit& plane = cand.layer.plane;
    d_.timings.push_back({"bins", bins_ms_});
    d_.timings.push_back({"ransac", ransac_ms_});
    d_.bins = bins.history;
    d_.segmented_points = cand.layer.band.size();
    if (bins.points.size() < 3 || cand.layer.band.size() < 3) {
      return Stop{Status::NoPoints, "bin segmentation left no points"};
    }
    if (!plane.found) return Stop{Status::NoPlane, "RANSAC found no plane"};
    d_.plane = plane.coeffs;
    d_.residual_m = plane.residual_rms_m;
    d_.tilt_deg = plane.tilt_deg;
    d_.inliers = cand.inliers.size();
    if (plane.inliers.size() < s_.plane.min_inliers) {
      std::ostringstream os;
      os << plane.inliers.size() << " voxel inliers < " << s_.plane.min_inliers;
      return Stop{Status::TooFewInliers, os.str()};
    }
    if (plane.tilt_deg > s_.plane.max_tilt_deg) {
      std::ostringstream os;
      os << "plane tilt " << plane.tilt_deg << " deg > " << s_.plane.max_tilt_deg;
      return Stop{Status::Tilted, os.str()};
    }
    d_.paper = cand.paper;
    d_.improved = cand.improved;
    d_.timings.push_back({"estimate", estimate_ms_});
    return std::nullopt;
  }

  /// Both estimates' probe targets (obstacles from the octree output: flying pixels between
  /// a leaf and the soil are gone); the configured method's is reported.
  const SurfaceEstimate& plan_targets(const Candidate& cand) {
    const auto t = Clock::now();
    const TargetPlanner planner(s_.target);
    const PlaneFit& plane = cand.layer.plane;
    planner.plan(d_.paper, plane.coeffs, filtered_.points, cand.soil);
    if (d_.improved.valid) planner.plan(d_.improved, plane.coeffs, filtered_.points, cand.soil);
    d_.timings.push_back({"target", ms_since(t)});
    const SurfaceEstimate& chosen =
        (s_.method == "rim" && d_.improved.valid) ? d_.improved : d_.paper;
    d_.method = chosen.method;
    d_.center = chosen.center;
    d_.g_min = chosen.g_min;
    d_.target = chosen.target;
    d_.soil_points = cand.soil;
    d_.soil_views = cand.soil_views;
    return chosen;
  }

  /// The soil's colour in the first view's image (within the chosen soil disk) and the white
  /// reference label over the rim on the camera's side.
  void appearance(const Candidate& cand, const SurfaceEstimate& chosen) {
    const RgbView* rgb = first_rgb();
    if (rgb == nullptr) return;
    const auto t = Clock::now();
    if (rgb_ok_) {
      const Points& soil = cand.soil;
      const std::vector<std::uint32_t>& soil_pixels = cand.soil_pixels;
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
      d_.appearance = appearance.compute(*rgb, px);
      const double r_pot = chosen.rim_radius_m > 0.0 ? chosen.rim_radius_m : r_exp_;
      const double z_top = pot_.table_z + pot_.pot_height_m;
      std::vector<std::uint32_t> ref_px;
      for (std::size_t i = 0; i < cropped_.points.size(); ++i) {
        const auto& p = cropped_.points[i];
        if (p.z() > z_top + 0.005 || p.z() < z_top - 0.03) continue;
        const double dx = p.x() - chosen.center.x(), dy = p.y() - chosen.center.y();
        const double r = std::hypot(dx, dy);
        if (r < 0.8 * r_pot || r > r_pot + 0.02 || dy > -0.5 * r) continue;
        if (cropped_.pixels[i] != kNoPixel) ref_px.push_back(cropped_.pixels[i]);
      }
      d_.appearance.reference_lightness = appearance.reference_lightness(*rgb, ref_px);
      d_.appearance_pixels = std::move(px);
      d_.reference_pixels = std::move(ref_px);
    }
    d_.timings.push_back({"appearance", ms_since(t)});
  }

  const PipelineSettings& s_;
  const std::vector<ViewInput>& views_;
  const PotContext& pot_;
  Detection d_;
  Clock::time_point start_;
  CroppedCloud cropped_;
  std::vector<std::uint8_t> point_view_;  ///< per cropped point: its view
  FilteredCloud filtered_;
  Points below_top_;
  const Points* bin_input_ = nullptr;  ///< what Eq. 2-3 segments (below the pot top's margin)
  double r_exp_ = 0.0;                 ///< expected pot top radius
  double thr_ = 0.0;                   ///< plane inlier distance
  double z_floor_ = 0.0;               ///< table top + margin
  bool rgb_ok_ = false;                ///< the first view's image matches its cloud
  double bins_ms_ = 0.0, ransac_ms_ = 0.0, estimate_ms_ = 0.0;
};

}  // namespace

Detection SoilSurfacePipeline::detect(const std::vector<ViewInput>& views, const PotContext& pot,
                                      const PointFilter& keep) const {
  return Detector(s_, views, pot).detect(keep);
}

}  // namespace iwm::soil_surface
