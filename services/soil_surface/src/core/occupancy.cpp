// OctoMap occupancy of one visit: insertion from each camera origin with rays clipped to the
// map's box, a dense copy of the box for queries, the canopy and the probe path.
#include "iwm/soil_surface/occupancy.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

namespace {

using Clock = std::chrono::steady_clock;

/// The part [t0, t1] of the segment a + t (b - a), t in [0, 1], inside the box; false when
/// the segment misses it (slab method).
bool clip_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                  const Eigen::Vector3d& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (a[i] < lo[i] || a[i] > hi[i]) return false;
      continue;
    }
    double ta = (lo[i] - a[i]) / d[i], tb = (hi[i] - a[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

octomap::point3d to_o(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

}  // namespace

struct OccupancyMap::Impl {
  explicit Impl(double res) : tree(res) {}
  octomap::OcTree tree;
  octomap::KeyRay ray;
  std::vector<std::uint32_t> stamp;  ///< per box voxel: last view's mark (see insert)
  std::uint32_t view = 0;
};

struct OccupancyMap::Columns {
  /// CV_32F, metres from the cell centre to the nearest obstacle column of the probe, the
  /// flange body and the camera body (empty without a camera body)
  cv::Mat probe_dist, body_dist, camera_dist;
};

void set_camera_body(OccupancySettings& s, const Eigen::Isometry3d& T_flange_camera,
                     const Eigen::Vector3d& size_m) {
  s.camera_a = s.camera_b = Eigen::Vector2d::Zero();
  s.camera_radius_m = s.camera_bottom_m = 0.0;
  if (!(size_m.minCoeff() > 0.0)) return;
  // The box's corners relative to the tip at the probing orientation (yaw 0): the flange is
  // tool_length above the tip, the camera at T_f^c from the flange, its body behind the
  // optical origin.
  const Eigen::Matrix3d R = common::probe_down_rotation(0.0);
  const Eigen::Vector3d flange(0.0, 0.0, s.tool_length_m);
  std::vector<Eigen::Vector3d> corners;
  for (const double x : {-0.5, 0.5}) {
    for (const double y : {-0.5, 0.5}) {
      for (const double z : {-1.0, 0.0}) {
        const Eigen::Vector3d c(x * size_m.x(), y * size_m.y(), z * size_m.z());
        corners.push_back(flange + R * (T_flange_camera * c));
      }
    }
  }
  // The stadium over the corners' footprint: along the footprint's longest extent, as wide as
  // it is across (a rectangle with half disks on its ends: conservative by the radius there).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double bottom = std::numeric_limits<double>::infinity();
  for (const auto& c : corners) {
    mean += c.head<2>() / static_cast<double>(corners.size());
    bottom = std::min(bottom, c.z());
  }
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& c : corners) cov += (c.head<2>() - mean) * (c.head<2>() - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d u = eig.eigenvectors().col(1), v = eig.eigenvectors().col(0);
  double a0 = INFINITY, a1 = -INFINITY, b0 = INFINITY, b1 = -INFINITY;
  for (const auto& c : corners) {
    const Eigen::Vector2d d = c.head<2>() - mean;
    a0 = std::min(a0, d.dot(u));
    a1 = std::max(a1, d.dot(u));
    b0 = std::min(b0, d.dot(v));
    b1 = std::max(b1, d.dot(v));
  }
  const Eigen::Vector2d mid = mean + 0.5 * (b0 + b1) * v;
  s.camera_a = mid + a0 * u;
  s.camera_b = mid + a1 * u;
  s.camera_radius_m = 0.5 * (b1 - b0);
  s.camera_bottom_m = bottom;
}

OccupancyMap::OccupancyMap(OccupancySettings s, const Eigen::Vector3d& c, double pot_radius_m,
                           double pot_top_z)
    : impl_(std::make_unique<Impl>(s.resolution_m)), s_(s) {
  const double r = s_.resolution_m;
  // The box on OctoMap's voxel grid (voxel k spans [k r, (k + 1) r) about the origin), so that
  // a dense cell is exactly one voxel.
  lo_ = Eigen::Vector3d(c.x() - s_.box_half_width_m, c.y() - s_.box_half_width_m,
                        c.z() - s_.box_below_table_m);
  hi_ = Eigen::Vector3d(c.x() + s_.box_half_width_m, c.y() + s_.box_half_width_m,
                        c.z() + s_.box_height_m);
  for (int a = 0; a < 3; ++a) {
    lo_[a] = std::floor(lo_[a] / r) * r;
    hi_[a] = std::ceil(hi_[a] / r) * r;
  }
  nx_ = static_cast<int>(std::lround((hi_.x() - lo_.x()) / r));
  ny_ = static_cast<int>(std::lround((hi_.y() - lo_.y()) / r));
  nz_ = static_cast<int>(std::lround((hi_.z() - lo_.z()) / r));
  // Free space is kept where the path, the canopy and the carving look: a cylinder of radius
  // box_half_width_m about the pot axis, and below the pot's top only inside its wall (the
  // table round the pot is of no use and would double the updates).
  kmin_.assign(static_cast<std::size_t>(nx_) * ny_, nz_);
  const int k_top = std::clamp(static_cast<int>(std::floor((pot_top_z - lo_.z()) / r)), 0, nz_);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const double rad = std::hypot(lo_.x() + (i + 0.5) * r - c.x(), lo_.y() + (j + 0.5) * r - c.y());
      int& k = kmin_[static_cast<std::size_t>(j) * nx_ + i];
      if (rad <= pot_radius_m + 0.01) {
        k = 0;
      } else if (rad <= s_.box_half_width_m) {
        k = k_top;
      }
    }
  }
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

InsertStats OccupancyMap::insert(const CloudView& cloud, const Eigen::Isometry3d& T) {
  const auto t_start = Clock::now();
  InsertStats st;
  auto& tree = impl_->tree;
  if (!cloud.check().empty() || cloud.data == nullptr) return st;
  const Eigen::Vector3d o = T.translation();
  const Eigen::Matrix3d R = T.linear();
  // A little inside the box so that a clipped end falls in its last voxel, not the next one.
  const double eps = 1e-4;
  const Eigen::Vector3d lo_in = lo_ + Eigen::Vector3d::Constant(eps),
                        hi_in = hi_ - Eigen::Vector3d::Constant(eps);
  // Distinct voxels are found with per-view stamps on the box's grid (no hashing): a voxel is
  // a hit, or an exit (where a ray to a return beyond the box leaves it), or free, in this view.
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_ * nz_;
  if (impl_->stamp.size() != n) impl_->stamp.assign(n, 0);
  const std::uint32_t hit_mark = 3 * ++impl_->view, exit_mark = hit_mark + 1,
                      free_mark = hit_mark + 2;
  auto& stamp = impl_->stamp;
  const octomap::OcTreeKey key_lo = tree.coordToKey(to_o(lo_ + Eigen::Vector3d::Constant(0.5 * s_.resolution_m)));
  auto index_of = [&](const octomap::OcTreeKey& k) -> long {
    const int i = static_cast<int>(k[0]) - key_lo[0], j = static_cast<int>(k[1]) - key_lo[1],
              kk = static_cast<int>(k[2]) - key_lo[2];
    if (i < 0 || j < 0 || kk < 0 || i >= nx_ || j >= ny_ || kk >= nz_) return -1;
    return static_cast<long>(index(i, j, kk));
  };
  std::vector<octomap::OcTreeKey> hits, exits;
  // A flying pixel (a depth between a surface and what lies behind it) is on neither surface:
  // its depth jumps by more than edge_filter_m to both neighbours along a row or a column.
  const bool edge = s_.edge_filter_m > 0.0 && cloud.height > 2 && cloud.width > 2;
  auto depth_at = [&](std::uint32_t u, std::uint32_t v) {
    float x, y, z;
    cloud.xyz(u, v, x, y, z);
    return std::isfinite(z) ? z : std::numeric_limits<float>::infinity();
  };
  const float jump = static_cast<float>(s_.edge_filter_m);
  auto flying = [&](std::uint32_t u, std::uint32_t v, float z) {
    if (u > 0 && u + 1 < cloud.width && std::abs(depth_at(u - 1, v) - z) > jump &&
        std::abs(depth_at(u + 1, v) - z) > jump) {
      return true;
    }
    return v > 0 && v + 1 < cloud.height && std::abs(depth_at(u, v - 1) - z) > jump &&
           std::abs(depth_at(u, v + 1) - z) > jump;
  };
  const double max_r2 = s_.max_range_m * s_.max_range_m;
  for (std::uint32_t v = 0; v < cloud.height; ++v) {
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      float xyz[3];
      cloud.xyz(u, v, xyz[0], xyz[1], xyz[2]);
      if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) continue;
      const Eigen::Vector3d pc(xyz[0], xyz[1], xyz[2]);
      if (pc.squaredNorm() > max_r2) continue;
      if (edge && flying(u, v, xyz[2])) {
        ++st.flying;
        continue;
      }
      ++st.points;
      const Eigen::Vector3d p = o + R * pc;
      bool inside = (p.array() >= lo_in.array()).all() && (p.array() <= hi_in.array()).all();
      Eigen::Vector3d q = p;
      if (!inside) {
        // A return beyond the box: the ray's part inside the box is free.
        double t0, t1;
        if (!clip_segment(o, p, lo_in, hi_in, t0, t1)) continue;
        q = o + t1 * (p - o);
      }
      const octomap::OcTreeKey k = tree.coordToKey(to_o(q));
      const long idx = index_of(k);
      if (idx < 0) continue;
      if (inside) {
        if (stamp[idx] != hit_mark) {
          stamp[idx] = hit_mark;
          hits.push_back(k);
        }
      } else if (stamp[idx] != hit_mark && stamp[idx] != exit_mark) {
        stamp[idx] = exit_mark;
        exits.push_back(k);
      }
    }
  }
  st.endpoints = hits.size();
  st.rays = hits.size() + exits.size();
  // Each distinct voxel's centre is the end of its ray (OctoMap's discretised insertion); the
  // ray starts where it enters the box. A voxel hit in this view is never freed by it.
  auto cast = [&](const octomap::OcTreeKey& k) {
    const octomap::point3d e = tree.keyToCoord(k);
    const Eigen::Vector3d end(e.x(), e.y(), e.z());
    double t0 = 0.0, t1 = 1.0;
    if (!clip_segment(o, end, lo_in, hi_in, t0, t1)) return;
    const Eigen::Vector3d start = o + t0 * (end - o);
    if (!tree.computeRayKeys(to_o(start), e, impl_->ray)) return;
    for (const auto& rk : impl_->ray) {
      const long idx = index_of(rk);
      if (idx >= 0 && stamp[idx] != hit_mark) stamp[idx] = free_mark;
    }
  };
  for (const auto& k : hits) cast(k);
  for (const auto& k : exits) {
    cast(k);
    const long idx = index_of(k);
    if (stamp[idx] == exit_mark) stamp[idx] = free_mark;
  }
  // Updates in the grid's order (neighbouring keys share most of their path in the tree).
  for (int kk = 0; kk < nz_; ++kk) {
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        if (kk < kmin_[static_cast<std::size_t>(j) * nx_ + i] ||
            stamp[index(i, j, kk)] != free_mark) {
          continue;
        }
        octomap::OcTreeKey key(static_cast<octomap::key_type>(key_lo[0] + i),
                               static_cast<octomap::key_type>(key_lo[1] + j),
                               static_cast<octomap::key_type>(key_lo[2] + kk));
        tree.updateNode(key, false, true);
        ++st.free_voxels;
      }
    }
  }
  for (const auto& k : hits) tree.updateNode(k, true, true);
  finished_ = false;
  st.ms = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  return st;
}

void OccupancyMap::finish() {
  auto& tree = impl_->tree;
  tree.updateInnerOccupancy();
  dense_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, Cell::Unknown);
  const double r = s_.resolution_m;
  for (auto it = tree.begin_leafs_bbx(to_o(lo_ + Eigen::Vector3d::Constant(0.5 * r)),
                                      to_o(hi_ - Eigen::Vector3d::Constant(0.5 * r)));
       it != tree.end_leafs_bbx(); ++it) {
    const Cell c = tree.isNodeOccupied(*it) ? Cell::Occupied : Cell::Free;
    const double half = 0.5 * it.getSize();
    const octomap::point3d q = it.getCoordinate();
    // A pruned leaf covers several cells.
    const int i0 = std::max(0, static_cast<int>(std::lround((q.x() - half - lo_.x()) / r)));
    const int j0 = std::max(0, static_cast<int>(std::lround((q.y() - half - lo_.y()) / r)));
    const int k0 = std::max(0, static_cast<int>(std::lround((q.z() - half - lo_.z()) / r)));
    const int i1 = std::min(nx_, static_cast<int>(std::lround((q.x() + half - lo_.x()) / r)));
    const int j1 = std::min(ny_, static_cast<int>(std::lround((q.y() + half - lo_.y()) / r)));
    const int k1 = std::min(nz_, static_cast<int>(std::lround((q.z() + half - lo_.z()) / r)));
    for (int k = k0; k < k1; ++k) {
      for (int j = j0; j < j1; ++j) {
        for (int i = i0; i < i1; ++i) dense_[index(i, j, k)] = c;
      }
    }
  }
  finished_ = true;
}

OccupancyMap::Cell OccupancyMap::cell(const Eigen::Vector3f& p) const {
  if (!finished_) return Cell::Unknown;
  const double r = s_.resolution_m;
  const int i = static_cast<int>(std::floor((p.x() - lo_.x()) / r));
  const int j = static_cast<int>(std::floor((p.y() - lo_.y()) / r));
  const int k = static_cast<int>(std::floor((p.z() - lo_.z()) / r));
  if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) return Cell::Unknown;
  return dense_[index(i, j, k)];
}

OccupancyMap::Columns OccupancyMap::columns(const Eigen::Vector4d& plane) const {
  const double r = s_.resolution_m;
  // 0 where the column holds an occupied or unknown voxel in the swept height, 255 elsewhere.
  const bool with_camera = s_.camera_radius_m > 0.0;
  cv::Mat probe(ny_, nx_, CV_8U, cv::Scalar(255)), body(ny_, nx_, CV_8U, cv::Scalar(255));
  cv::Mat camera(ny_, nx_, CV_8U, cv::Scalar(255));
  for (int j = 0; j < ny_; ++j) {
    const double y = lo_.y() + (j + 0.5) * r;
    for (int i = 0; i < nx_; ++i) {
      const double x = lo_.x() + (i + 0.5) * r;
      const double zs = plane_z(plane, x, y);
      const double z_probe = zs + s_.plant_min_height_m;
      const double z_body = zs - s_.insertion_depth_m + s_.tool_length_m;
      const double z_camera = zs - s_.insertion_depth_m + s_.camera_bottom_m;
      const int kp = std::max(0, static_cast<int>(std::floor((z_probe - lo_.z()) / r + 0.5)));
      const int kb = std::max(0, static_cast<int>(std::floor((z_body - lo_.z()) / r)));
      const int kc =
          with_camera ? std::max(0, static_cast<int>(std::floor((z_camera - lo_.z()) / r))) : nz_;
      const int k_all = std::max({kp, kb, with_camera ? kc : 0});
      for (int k = std::min({kp, kb, kc}); k < nz_; ++k) {
        if (dense_[index(i, j, k)] == Cell::Free) continue;
        if (k >= kp) probe.at<std::uint8_t>(j, i) = 0;
        if (k >= kb) body.at<std::uint8_t>(j, i) = 0;
        if (k >= kc) camera.at<std::uint8_t>(j, i) = 0;
        if (k >= k_all) break;
      }
    }
  }
  Columns c;
  cv::distanceTransform(probe, c.probe_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(body, c.body_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // Cells to metres, measured to the obstacle voxel's near face rather than its centre.
  c.probe_dist = c.probe_dist * r - 0.5 * r;
  c.body_dist = c.body_dist * r - 0.5 * r;
  if (with_camera) {
    cv::distanceTransform(camera, c.camera_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    c.camera_dist = c.camera_dist * r - 0.5 * r;
  }
  return c;
}

double OccupancyMap::clearance(const Columns& c, int i, int j, double yaw_rad,
                               double stop_below) const {
  double cl = std::min(c.probe_dist.at<float>(j, i) - s_.probe_radius_m,
                       c.body_dist.at<float>(j, i) - s_.body_radius_m);
  if (c.camera_dist.empty() || cl < stop_below) return cl;
  // The camera's stadium turned by the yaw, sampled along its segment every half voxel;
  // outside the map's box nothing is known of the plant, and nothing is there but the pot.
  const double r = s_.resolution_m;
  const Eigen::Rotation2Dd rot(yaw_rad);
  const Eigen::Vector2d tip(lo_.x() + (i + 0.5) * r, lo_.y() + (j + 0.5) * r);
  const Eigen::Vector2d a = tip + rot * s_.camera_a, b = tip + rot * s_.camera_b;
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.5 * r))));
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
    const int ci = static_cast<int>(std::floor((p.x() - lo_.x()) / r));
    const int cj = static_cast<int>(std::floor((p.y() - lo_.y()) / r));
    if (ci < 0 || cj < 0 || ci >= nx_ || cj >= ny_) continue;
    cl = std::min(cl, c.camera_dist.at<float>(cj, ci) - s_.camera_radius_m);
    if (cl < stop_below) return cl;
  }
  return cl;
}

double OccupancyMap::clearance_at(const Eigen::Vector4d& plane, const Eigen::Vector2d& xy,
                                  double yaw_rad) const {
  if (!finished_) return -1.0;
  const double r = s_.resolution_m;
  const int i = static_cast<int>(std::floor((xy.x() - lo_.x()) / r));
  const int j = static_cast<int>(std::floor((xy.y() - lo_.y()) / r));
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return -1.0;
  return clearance(columns(plane), i, j, yaw_rad);
}

ClearPath OccupancyMap::plan_path(const Eigen::Vector4d& plane, const Eigen::Vector2d& disk_center,
                                  double disk_radius_m, const Eigen::Vector3d& preferred,
                                  const std::vector<Eigen::Vector3f>& soil) const {
  ClearPath out;
  if (!finished_) {
    out.reason = "the occupancy map was not built";
    return out;
  }
  const double r = s_.resolution_m;
  const Columns c = columns(plane);
  // Observed soil: distance from each cell to the nearest cell holding a soil point.
  cv::Mat no_soil(ny_, nx_, CV_8U, cv::Scalar(255)), soil_dist;
  for (const auto& p : soil) {
    const int i = static_cast<int>(std::floor((p.x() - lo_.x()) / r));
    const int j = static_cast<int>(std::floor((p.y() - lo_.y()) / r));
    if (i >= 0 && j >= 0 && i < nx_ && j < ny_) no_soil.at<std::uint8_t>(j, i) = 0;
  }
  cv::distanceTransform(no_soil, soil_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const std::vector<double> yaws =
      s_.approach_yaws_rad.empty() ? std::vector<double>{0.0} : s_.approach_yaws_rad;
  // The best yaw at a cell: the largest clearance, ties (within 0.1 mm) to the earlier yaw.
  // `exact` false: a yaw is given up as soon as it is below the margin or cannot beat the best
  // so far (the result is exact when it is clear, an upper bound below the margin otherwise).
  auto best_yaw = [&](int i, int j, double& yaw, bool exact) {
    double best = -std::numeric_limits<double>::infinity();
    for (const double y : yaws) {
      const double stop = exact ? -std::numeric_limits<double>::infinity()
                                : std::max(best + 1e-4, s_.margin_m);
      const double cl = clearance(c, i, j, y, stop);
      if (cl > best + 1e-4) {
        best = cl;
        yaw = y;
      }
    }
    return best;
  };
  const bool has_pref = preferred.allFinite();
  if (has_pref) {
    const int i = static_cast<int>(std::floor((preferred.x() - lo_.x()) / r));
    const int j = static_cast<int>(std::floor((preferred.y() - lo_.y()) / r));
    if (i >= 0 && j >= 0 && i < nx_ && j < ny_) {
      out.preferred_clearance_m = clearance(c, i, j, yaws.front());
    }
  }
  const double r_max = disk_radius_m - s_.wall_clearance_m;
  if (!(r_max > 0.0)) {
    out.reason = "the soil disk is too small for a target clear of the wall";
    return out;
  }
  double best_d = std::numeric_limits<double>::infinity(), best_c = -1.0;
  // The candidates: on the soil disk inside the wall's clearance, with observed soil near.
  std::vector<std::pair<int, int>> cells;
  for (int j = 0; j < ny_; ++j) {
    const double y = lo_.y() + (j + 0.5) * r;
    for (int i = 0; i < nx_; ++i) {
      const double x = lo_.x() + (i + 0.5) * r;
      if (std::hypot(x - disk_center.x(), y - disk_center.y()) > r_max) continue;
      if (soil_dist.at<float>(j, i) * r > s_.soil_support_radius_m) continue;
      cells.emplace_back(i, j);
    }
  }
  out.candidates = cells.size();
  for (const auto& [i, j] : cells) {
    const double x = lo_.x() + (i + 0.5) * r, y = lo_.y() + (j + 0.5) * r;
    double yaw = yaws.front();
    const double cl = best_yaw(i, j, yaw, false);
    if (cl < s_.margin_m) continue;
    ++out.clear_candidates;
    const double d = has_pref ? std::hypot(x - preferred.x(), y - preferred.y()) : -cl;
    if (d < best_d - 1e-3 || (d < best_d + 1e-3 && cl > best_c)) {
      best_d = d;
      best_c = cl;
      out.yaw_rad = yaw;
      out.target = Eigen::Vector3d(x, y, plane_z(plane, x, y));
    }
  }
  if (out.clear_candidates == 0) {
    // The best clearance there is, exactly (the search above stopped at the margin).
    double max_seen_clearance = -std::numeric_limits<double>::infinity();
    for (const auto& [i, j] : cells) {
      double yaw = 0.0;
      max_seen_clearance = std::max(max_seen_clearance, best_yaw(i, j, yaw, true));
    }
    std::ostringstream os;
    os.precision(3);
    if (out.candidates == 0) {
      os << "no observed soil within " << 1e3 * r_max << " mm of the soil centre";
    } else {
      os << "none of " << out.candidates << " targets on the seen soil has the probe, the "
         << "flange" << (c.camera_dist.empty() ? "" : " and the camera")
         << " clear of occupied or unseen voxels at any of " << yaws.size()
         << " flange yaws (best clearance "
         << 1e3 * max_seen_clearance << " mm < margin " << 1e3 * s_.margin_m << " mm)";
    }
    out.reason = os.str();
    out.clearance_m = out.candidates == 0 ? -1.0 : max_seen_clearance;
    return out;
  }
  out.found = true;
  out.clearance_m = best_c;
  return out;
}

Canopy OccupancyMap::canopy(const Eigen::Vector4d& plane, const Eigen::Vector2d& pot_center,
                            double pot_radius_m, double pot_top_z) const {
  Canopy out;
  if (!finished_) return out;
  const double r = s_.resolution_m;
  const double soil_z = plane_z(plane, pot_center.x(), pot_center.y());
  // Plant voxels: occupied, above the soil, and either inside the pot's wall or above its rim
  // (the pot itself is not plant).
  const double r_inside = std::max(0.0, pot_radius_m - 0.01);
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(nx_) * ny_, 0);
  double top = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < nz_; ++k) {
    const double z = lo_.z() + (k + 0.5) * r;
    for (int j = 0; j < ny_; ++j) {
      const double y = lo_.y() + (j + 0.5) * r;
      for (int i = 0; i < nx_; ++i) {
        if (dense_[index(i, j, k)] != Cell::Occupied) continue;
        const double x = lo_.x() + (i + 0.5) * r;
        if (z < plane_z(plane, x, y) + s_.plant_min_height_m) continue;
        const double rad = std::hypot(x - pot_center.x(), y - pot_center.y());
        if (rad > r_inside && z < pot_top_z + 2.0 * r) continue;
        ++out.voxels;
        top = std::max(top, z + 0.5 * r);
        covered[static_cast<std::size_t>(j) * nx_ + i] = 1;
      }
    }
  }
  std::size_t disk = 0, hit = 0;
  for (int j = 0; j < ny_; ++j) {
    const double y = lo_.y() + (j + 0.5) * r;
    for (int i = 0; i < nx_; ++i) {
      const double x = lo_.x() + (i + 0.5) * r;
      if (std::hypot(x - pot_center.x(), y - pot_center.y()) > pot_radius_m) continue;
      ++disk;
      hit += covered[static_cast<std::size_t>(j) * nx_ + i];
    }
  }
  out.cover_frac = disk == 0 ? 0.0 : static_cast<double>(hit) / static_cast<double>(disk);
  out.height_m = out.voxels == 0 ? 0.0 : top - soil_z;
  out.volume_m3 = static_cast<double>(out.voxels) * r * r * r;
  return out;
}

std::string OccupancyMap::binary() const {
  std::ostringstream os;
  impl_->tree.writeBinaryData(os);
  return os.str();
}

bool OccupancyMap::write_bt(const std::string& path, std::string* error) const {
  std::ofstream f(path, std::ios::binary);
  if (!f || !impl_->tree.writeBinaryConst(f) || !f.flush()) {
    if (error) *error = "cannot write the octomap to '" + path + "'";
    return false;
  }
  return true;
}

std::size_t OccupancyMap::leaf_count() const { return impl_->tree.getNumLeafNodes(); }

std::size_t OccupancyMap::occupied_count() const {
  std::size_t n = 0;
  for (const auto c : dense_) n += c == Cell::Occupied;
  return n;
}

}  // namespace iwm::soil_surface
