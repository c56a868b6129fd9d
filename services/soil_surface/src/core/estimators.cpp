#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <random>
#include <sstream>
#include <unordered_map>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double hi = *mid;
  const double lo = *std::max_element(v.begin(), mid);
  return 0.5 * (lo + hi);
}

double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// Algebraic (Kasa) circle fit followed by a few Gauss-Newton steps on the geometric error.
bool refine_circle(const std::vector<Eigen::Vector2d>& pts, Eigen::Vector2d& c, double& r) {
  if (pts.size() < 3) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    const double rhs = -(p.squaredNorm());
    A += row * row.transpose();
    b += row * rhs;
  }
  const Eigen::Vector3d s = A.ldlt().solve(b);
  if (!s.allFinite()) return false;
  c = Eigen::Vector2d(-0.5 * s[0], -0.5 * s[1]);
  const double r2 = c.squaredNorm() - s[2];
  if (!(r2 > 0.0)) return false;
  r = std::sqrt(r2);
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const auto& p : pts) {
      const Eigen::Vector2d d = p - c;
      const double dn = d.norm();
      if (dn < 1e-9) continue;
      const double res = dn - r;
      const Eigen::Vector3d J(-d.x() / dn, -d.y() / dn, -1.0);
      JtJ += J * J.transpose();
      Jtr += J * res;
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    c += step.head<2>();
    r += step[2];
    if (step.norm() < 1e-7) break;
  }
  return std::isfinite(r) && r > 0.0;
}

}  // namespace

SurfaceEstimate paper_estimate(const Points& inliers) {
  SurfaceEstimate e;
  e.method = "paper";
  if (inliers.empty()) return e;
  std::vector<double> xs, ys, zs;
  xs.reserve(inliers.size());
  ys.reserve(inliers.size());
  zs.reserve(inliers.size());
  double ymin = INFINITY;
  for (const auto& p : inliers) {
    xs.push_back(p.x());
    ys.push_back(p.y());
    zs.push_back(p.z());
    ymin = std::min(ymin, static_cast<double>(p.y()));
  }
  e.center = Eigen::Vector3d(median_of(xs), median_of(ys), median_of(zs));
  e.g_min = Eigen::Vector3d(e.center.x(), ymin, e.center.z());
  e.valid = e.center.allFinite();
  return e;
}

void TargetPlanner::plan(SurfaceEstimate& est, const Eigen::Vector4d& plane,
                         const Points& obstacles, const Points& soil) const {
  est.target_safe = false;
  if (!est.valid) {
    est.target_reason = "no estimate";
    return;
  }
  const bool disk = est.soil_radius_m > 0.0;
  const Eigen::Vector2d c = est.center.head<2>();
  // Low plant parts (the stem, drooping leaves) inside the pot; the pot wall is excluded when
  // the disk is known.
  std::vector<Eigen::Vector2d> obs;
  for (const auto& p : obstacles) {
    const Eigen::Vector3d q = p.cast<double>();
    const double h = plane_distance(plane, q);
    if (h < s_.obstacle_min_height_m || h > s_.obstacle_max_height_m) continue;
    if (disk && (q.head<2>() - c).norm() > est.soil_radius_m - 0.004) continue;
    obs.push_back(q.head<2>());
  }
  std::string reason;
  bool first = true;
  const double sc2 = s_.stem_clearance_m * s_.stem_clearance_m;
  const double ss2 = s_.soil_support_radius_m * s_.soil_support_radius_m;
  const double lateral[5] = {0.0, -1.0, 1.0, -2.0, 2.0};
  for (double off = s_.offset_m; off <= s_.max_offset_m + 1e-9; off += s_.step_m) {
    for (double lat : lateral) {
      Eigen::Vector3d t = est.g_min + Eigen::Vector3d(lat * s_.lateral_step_m, off, 0.0);
      t.z() = plane_z(plane, t.x(), t.y());
      if (first) {
        est.target = t;
        first = false;
      }
      if (disk) {
        if ((t.head<2>() - c).norm() > est.soil_radius_m - s_.wall_clearance_m) {
          reason = "target within wall clearance";
          continue;
        }
      } else {
        bool supported = false;
        for (const auto& p : soil) {
          const double dx = p.x() - t.x(), dy = p.y() - t.y();
          if (dx * dx + dy * dy <= ss2) {
            supported = true;
            break;
          }
        }
        if (!supported) {
          reason = "target not on observed soil";
          continue;
        }
      }
      std::size_t near = 0;
      for (const auto& o : obs) {
        if ((o - t.head<2>()).squaredNorm() <= sc2) ++near;
      }
      if (near >= s_.obstacle_min_points) {
        reason = "plant (stem) within clearance";
        continue;
      }
      est.target = t;
      est.target_safe = true;
      est.target_reason.clear();
      return;
    }
  }
  std::ostringstream os;
  os << "no safe target " << s_.offset_m * 100 << "-" << s_.max_offset_m * 100
     << " cm beyond g_min: " << reason;
  est.target_reason = os.str();
}

std::optional<RimEstimator::Circle> RimEstimator::fit_circle(const std::vector<Eigen::Vector2d>& xy,
                                                             double r_min, double r_max,
                                                             std::uint64_t seed) const {
  if (xy.size() < 3) return std::nullopt;
  std::mt19937_64 rng(seed);
  // Score on a bounded subsample, refine on everything.
  std::vector<Eigen::Vector2d> sample = xy;
  constexpr std::size_t kMaxSample = 600;
  if (sample.size() > kMaxSample) {
    std::shuffle(sample.begin(), sample.end(), rng);
    sample.resize(kMaxSample);
  }
  std::uniform_int_distribution<std::size_t> pick(0, sample.size() - 1);
  const double thr = s_.inlier_threshold_m;
  std::size_t best_n = 0;
  Eigen::Vector2d best_c = Eigen::Vector2d::Zero();
  double best_r = 0.0;
  for (int it = 0; it < s_.iterations; ++it) {
    const auto& a = sample[pick(rng)];
    const auto& b = sample[pick(rng)];
    const auto& c = sample[pick(rng)];
    const double d =
        2.0 * (a.x() * (b.y() - c.y()) + b.x() * (c.y() - a.y()) + c.x() * (a.y() - b.y()));
    if (std::abs(d) < 1e-12) continue;
    const double ux = (a.squaredNorm() * (b.y() - c.y()) + b.squaredNorm() * (c.y() - a.y()) +
                       c.squaredNorm() * (a.y() - b.y())) /
                      d;
    const double uy = (a.squaredNorm() * (c.x() - b.x()) + b.squaredNorm() * (a.x() - c.x()) +
                       c.squaredNorm() * (b.x() - a.x())) /
                      d;
    const Eigen::Vector2d cc(ux, uy);
    const double r = (a - cc).norm();
    if (r < r_min || r > r_max) continue;
    std::size_t n = 0;
    for (const auto& p : sample) n += std::abs((p - cc).norm() - r) <= thr ? 1 : 0;
    if (n > best_n) {
      best_n = n;
      best_c = cc;
      best_r = r;
    }
  }
  if (best_n < 3) return std::nullopt;
  Circle out{best_c, best_r, 0};
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector2d> in;
    for (const auto& p : xy) {
      if (std::abs((p - out.c).norm() - out.r) <= thr) in.push_back(p);
    }
    Eigen::Vector2d c = out.c;
    double r = out.r;
    if (!refine_circle(in, c, r) || r < r_min || r > r_max) break;
    out.c = c;
    out.r = r;
  }
  for (const auto& p : xy) out.inliers += std::abs((p - out.c).norm() - out.r) <= thr ? 1 : 0;
  return out;
}

namespace {
/// 8-connected components of the occupied x/y grid cells; returns the component of each point.
std::vector<int> cluster_points(const Points& pts, double cell, std::size_t& n_comp) {
  auto key = [](std::int64_t i, std::int64_t j) {
    return (static_cast<std::uint64_t>(i + (1 << 30)) << 32) |
           static_cast<std::uint64_t>(j + (1 << 30));
  };
  std::unordered_map<std::uint64_t, int> cell_id;
  std::vector<std::pair<std::int64_t, std::int64_t>> cells;
  std::vector<int> point_cell(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const auto i = static_cast<std::int64_t>(std::floor(pts[k].x() / cell));
    const auto j = static_cast<std::int64_t>(std::floor(pts[k].y() / cell));
    auto [itr, inserted] = cell_id.emplace(key(i, j), static_cast<int>(cells.size()));
    if (inserted) cells.emplace_back(i, j);
    point_cell[k] = itr->second;
  }
  std::vector<int> comp(cells.size(), -1);
  int next = 0;
  for (std::size_t s = 0; s < cells.size(); ++s) {
    if (comp[s] >= 0) continue;
    std::queue<std::size_t> q;
    q.push(s);
    comp[s] = next;
    while (!q.empty()) {
      const auto cur = q.front();
      q.pop();
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) {
          auto f = cell_id.find(key(cells[cur].first + di, cells[cur].second + dj));
          if (f == cell_id.end() || comp[static_cast<std::size_t>(f->second)] >= 0) continue;
          comp[static_cast<std::size_t>(f->second)] = next;
          q.push(static_cast<std::size_t>(f->second));
        }
      }
    }
    ++next;
  }
  n_comp = static_cast<std::size_t>(next);
  std::vector<int> out(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k)
    out[k] = comp[static_cast<std::size_t>(point_cell[k])];
  return out;
}

Points select_component(const Points& pts, const std::vector<int>& comp, int id) {
  Points out;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    if (comp[k] == id) out.push_back(pts[k]);
  }
  return out;
}
}  // namespace

Points RimEstimator::largest_cluster(const Points& pts) const {
  if (pts.empty()) return {};
  std::size_t n = 0;
  const auto comp = cluster_points(pts, s_.cluster_cell_m, n);
  std::vector<std::size_t> size(n, 0);
  for (int c : comp) ++size[static_cast<std::size_t>(c)];
  const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  return select_component(pts, comp, best);
}

Points RimEstimator::nearest_cluster(const Points& pts, const Eigen::Vector2d& xy) const {
  if (pts.empty()) return {};
  std::size_t n = 0;
  const auto comp = cluster_points(pts, s_.cluster_cell_m, n);
  std::vector<std::size_t> size(n, 0);
  std::vector<Eigen::Vector2d> sum(n, Eigen::Vector2d::Zero());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const auto c = static_cast<std::size_t>(comp[k]);
    ++size[c];
    sum[c] += Eigen::Vector2d(pts[k].x(), pts[k].y());
  }
  const std::size_t largest = *std::max_element(size.begin(), size.end());
  int best = -1;
  double best_d = INFINITY;
  for (std::size_t c = 0; c < n; ++c) {
    if (size[c] * 10 < largest) continue;
    const double d = (sum[c] / static_cast<double>(size[c]) - xy).norm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(c);
    }
  }
  return select_component(pts, comp, best);
}

SurfaceEstimate RimEstimator::estimate(const Points& cropped, const Points& soil,
                                       const Eigen::Vector4d& plane, const PotContext& pot,
                                       const Eigen::Vector2d& hint) const {
  SurfaceEstimate e;
  e.method = "rim";
  const Points disk = hint.allFinite() ? nearest_cluster(soil, hint) : largest_cluster(soil);
  if (disk.size() < 3) {
    e.target_reason = "no soil cluster";
    return e;
  }
  const SurfaceEstimate prov = paper_estimate(disk);
  const double diameter =
      pot.pot_top_diameter_m > 0.0 ? pot.pot_top_diameter_m : s_.expected_diameter_m;
  const double r_exp = 0.5 * diameter;
  const double z_top = pot.table_z + pot.pot_height_m;
  const Eigen::Vector2d pc = prov.center.head<2>();
  // The flat top of the rim is seen from above all round, while its outer band is seen only
  // on the near side and the inner wall only on the far side: a circle through every rim
  // point is pulled towards the camera by half the rim width. So per angular sector take the
  // inner and the outer edge of the top annulus (3rd smallest / largest radius) and fit a
  // circle to each; the centre is their mean.
  constexpr int kRimSectors = 72;
  std::vector<std::vector<std::pair<double, Eigen::Vector2d>>> sectors(kRimSectors);
  std::size_t n_rim = 0;
  for (const auto& p : cropped) {
    if (p.z() < z_top - s_.band_below_m || p.z() > z_top + s_.band_above_m) continue;
    const Eigen::Vector2d q(p.x(), p.y());
    const Eigen::Vector2d dq = q - pc;
    const double d = dq.norm();
    if (d < 0.5 * r_exp || d > 1.6 * r_exp) continue;
    const int k = std::clamp(
        static_cast<int>((std::atan2(dq.y(), dq.x()) + M_PI) / (2.0 * M_PI) * kRimSectors), 0,
        kRimSectors - 1);
    sectors[static_cast<std::size_t>(k)].emplace_back(d, q);
    ++n_rim;
  }
  e.rim_points = n_rim;
  std::vector<Eigen::Vector2d> inner, outer;
  constexpr std::size_t kRank = 2;  // 3rd point from either end, against stray points
  for (auto& sec : sectors) {
    if (sec.size() < 2 * kRank + 3) continue;
    std::sort(sec.begin(), sec.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    inner.push_back(sec[kRank].second);
    outer.push_back(sec[sec.size() - 1 - kRank].second);
  }
  if (inner.size() < s_.min_sectors) {
    e.target_reason = "rim seen in too few sectors";
    return e;
  }
  const double r_lo = r_exp * (1.0 - s_.diameter_tolerance);
  const double r_hi = r_exp * (1.0 + s_.diameter_tolerance);
  const auto ci = fit_circle(inner, r_lo, r_hi, 1);
  const auto co = fit_circle(outer, r_lo, r_hi, 2);
  const bool ok_i = ci && ci->inliers >= s_.min_sectors;
  const bool ok_o = co && co->inliers >= s_.min_sectors;
  if (!ok_i && !ok_o) {
    e.target_reason = "no rim circle";
    return e;
  }
  Circle avg;
  if (ok_i && ok_o) {
    avg.c = 0.5 * (ci->c + co->c);
    avg.r = 0.5 * (ci->r + co->r);
    avg.inliers = ci->inliers + co->inliers;
  } else {
    avg = ok_i ? *ci : *co;
  }
  const std::optional<Circle> circle = avg;
  e.rim_radius_m = circle->r;
  // Soil disk radius: per 10-degree sector the outermost soil (2nd largest radius, against
  // noise); sectors hidden by the rim or leaves end short, so take an upper quantile.
  constexpr int kSectors = 36;
  std::vector<std::array<double, 2>> top(kSectors, {0.0, 0.0});
  std::vector<double> zs;
  zs.reserve(disk.size());
  for (const auto& p : disk) {
    const Eigen::Vector2d d(p.x() - circle->c.x(), p.y() - circle->c.y());
    const double r = d.norm();
    zs.push_back(p.z());
    if (r > circle->r) continue;
    const int s =
        std::clamp(static_cast<int>((std::atan2(d.y(), d.x()) + M_PI) / (2.0 * M_PI) * kSectors), 0,
                   kSectors - 1);
    auto& t = top[static_cast<std::size_t>(s)];
    if (r > t[0]) {
      t[1] = t[0];
      t[0] = r;
    } else if (r > t[1]) {
      t[1] = r;
    }
  }
  std::vector<double> sector_r;
  for (const auto& t : top) {
    if (t[1] > 0.0) sector_r.push_back(t[1]);
  }
  if (sector_r.size() < 6) {
    e.target_reason = "soil boundary not seen";
    return e;
  }
  // Sectors that reach the wall agree to within noise; occluded ones end short. The radius
  // is the median of the sectors within 4 mm of the upper quantile.
  const double r_top = quantile_of(sector_r, s_.soil_radius_quantile);
  std::vector<double> wall_sectors;
  for (double r : sector_r) {
    if (r >= r_top - 0.004 && r <= r_top + 0.004) wall_sectors.push_back(r);
  }
  e.soil_radius_m = median_of(wall_sectors);
  const double z =
      std::isfinite(plane_z(plane, circle->c.x(), circle->c.y())) ? median_of(zs) : std::nan("");
  e.center = Eigen::Vector3d(circle->c.x(), circle->c.y(), z);
  e.g_min = Eigen::Vector3d(circle->c.x(), circle->c.y() - e.soil_radius_m, z);
  e.valid = e.center.allFinite();
  return e;
}

}  // namespace iwm::soil_surface
