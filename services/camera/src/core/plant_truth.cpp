// The simulated plant's true geometry, sampled for scoring probe paths and canopy measurements.
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "iwm/camera/types.hpp"

namespace iwm::camera {

bool LeafTruth::contains(const Eigen::Vector3d& q) const {
  const Eigen::Vector3d l = (axes.transpose() * (q - center)).cwiseQuotient(semi_axes);
  return l.squaredNorm() <= 1.0;
}

std::vector<Eigen::Vector3d> PlantTruth::sample(double spacing_m) const {
  std::vector<Eigen::Vector3d> out;
  if (!present || !(spacing_m > 0.0)) return out;
  // Stem: rings of points on a grid inside the cylinder.
  const int nz = std::max(2, static_cast<int>(std::ceil((stem_z_hi - stem_z_lo) / spacing_m)) + 1);
  const int nr = std::max(1, static_cast<int>(std::ceil(stem_radius_m / spacing_m)));
  for (int k = 0; k < nz; ++k) {
    const double z = stem_z_lo + (stem_z_hi - stem_z_lo) * k / (nz - 1);
    out.emplace_back(stem_xy.x(), stem_xy.y(), z);
    for (int i = 1; i <= nr; ++i) {
      const double r = stem_radius_m * i / nr;
      const int na = std::max(6, static_cast<int>(std::ceil(2.0 * M_PI * r / spacing_m)));
      for (int a = 0; a < na; ++a) {
        const double ang = 2.0 * M_PI * a / na;
        out.emplace_back(stem_xy.x() + r * std::cos(ang), stem_xy.y() + r * std::sin(ang), z);
      }
    }
  }
  // Leaves: a grid in each ellipsoid's own axes, the unit ball's points kept.
  for (const auto& l : leaves) {
    int n[3];
    for (int a = 0; a < 3; ++a) {
      n[a] = std::max(2, static_cast<int>(std::ceil(2.0 * l.semi_axes[a] / spacing_m)) + 1);
    }
    for (int i = 0; i < n[0]; ++i) {
      for (int j = 0; j < n[1]; ++j) {
        for (int k = 0; k < n[2]; ++k) {
          const Eigen::Vector3d u(-1.0 + 2.0 * i / (n[0] - 1), -1.0 + 2.0 * j / (n[1] - 1),
                                  -1.0 + 2.0 * k / (n[2] - 1));
          // Through the thickness the outer layers would fall outside the ball: shrink them so
          // that at least the two faces are sampled.
          Eigen::Vector3d v = u;
          v.z() *= 0.7;
          if (v.squaredNorm() > 0.999) continue;
          out.push_back(l.center + l.axes * v.cwiseProduct(l.semi_axes));
        }
      }
    }
  }
  return out;
}

double PlantTruth::horizontal_clearance(const std::vector<Eigen::Vector3d>& samples,
                                        const Eigen::Vector2d& xy, double z_lo, double z_hi) {
  double best2 = std::numeric_limits<double>::infinity();
  for (const auto& q : samples) {
    if (q.z() < z_lo || q.z() > z_hi) continue;
    best2 = std::min(best2, (q.head<2>() - xy).squaredNorm());
  }
  return std::sqrt(best2);
}

double PlantTruth::top_z() const {
  if (!present) return -std::numeric_limits<double>::infinity();
  double top = stem_z_hi;
  for (const auto& l : leaves) {
    // The highest point of an ellipsoid: centre + |row z of (axes * diag(semi))|.
    const Eigen::Vector3d row = (l.axes * l.semi_axes.asDiagonal()).row(2).transpose();
    top = std::max(top, l.center.z() + row.norm());
  }
  return top;
}

double PlantTruth::cover_fraction(const std::vector<Eigen::Vector3d>& samples,
                                  const Eigen::Vector2d& center, double radius, double cell_m) {
  if (!(radius > 0.0) || !(cell_m > 0.0)) return 0.0;
  const int n = static_cast<int>(std::ceil(radius / cell_m));
  auto key = [n](int i, int j) { return static_cast<long>(i + n) * (2L * n + 1) + (j + n); };
  // A cell is covered when a sample lies in it; samples are ~1.5 mm apart, cells 2 mm.
  std::unordered_set<long> covered;
  for (const auto& q : samples) {
    const int i = static_cast<int>(std::floor((q.x() - center.x()) / cell_m + 0.5));
    const int j = static_cast<int>(std::floor((q.y() - center.y()) / cell_m + 0.5));
    if (std::abs(i) > n || std::abs(j) > n) continue;
    covered.insert(key(i, j));
  }
  std::size_t in_disk = 0, hit = 0;
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      if ((i * i + j * j) * cell_m * cell_m > radius * radius) continue;
      ++in_disk;
      hit += covered.count(key(i, j));
    }
  }
  return in_disk == 0 ? 0.0 : static_cast<double>(hit) / static_cast<double>(in_disk);
}

double PlantTruth::volume_m3(double z_from) const {
  if (!present) return 0.0;
  double v = M_PI * stem_radius_m * stem_radius_m * std::max(0.0, stem_z_hi - std::max(z_from, stem_z_lo));
  for (const auto& l : leaves) v += 4.0 / 3.0 * M_PI * l.semi_axes.prod();
  return v;
}

}  // namespace iwm::camera
