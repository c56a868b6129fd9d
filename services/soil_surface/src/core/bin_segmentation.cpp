#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

std::vector<double> BinSegmentation::scores(const std::vector<std::size_t>& counts) {
  std::vector<double> s(counts.size(), 0.0);
  auto term = [](double a, double b) { return std::abs(a - b) / (a + b + 1.0) * b; };
  for (std::size_t c = 0; c < counts.size(); ++c) {
    const double prev = c > 0 ? static_cast<double>(counts[c - 1]) : 0.0;
    const double next = c + 1 < counts.size() ? static_cast<double>(counts[c + 1]) : 0.0;
    const double cur = static_cast<double>(counts[c]);
    const double s1 = term(prev, cur);  // ||B_{c-1}| - |B_c|| / (|B_{c-1}| + |B_c| + 1) |B_c|
    const double s2 = term(next, cur);  // ||B_c| - |B_{c+1}|| / (|B_c| + |B_{c+1}| + 1) |B_c|
    s[c] = 0.5 * (s1 + s2);
  }
  return s;
}

BinResult BinSegmentation::apply(const Points& points) const {
  BinResult r;
  r.points = points;
  if (points.empty()) return r;
  double dz = s_.initial_dz_m;
  while (dz >= s_.final_dz_m - 1e-12 && r.points.size() >= 3) {
    float zmin = r.points.front().z(), zmax = zmin;
    for (const auto& p : r.points) {
      zmin = std::min(zmin, p.z());
      zmax = std::max(zmax, p.z());
    }
    const auto nb =
        static_cast<std::size_t>(std::max(1.0, std::ceil((static_cast<double>(zmax) - zmin) / dz)));
    BinIteration it;
    it.dz = dz;
    it.z0 = zmin;
    it.counts.assign(nb, 0);
    std::vector<float> bmin(nb, INFINITY), bmax(nb, -INFINITY);
    for (const auto& p : r.points) {
      const auto b = std::min(nb - 1, static_cast<std::size_t>((p.z() - zmin) / dz));
      ++it.counts[b];
      bmin[b] = std::min(bmin[b], p.z());
      bmax[b] = std::max(bmax[b], p.z());
    }
    it.scores = scores(it.counts);
    it.best =
        static_cast<int>(std::max_element(it.scores.begin(), it.scores.end()) - it.scores.begin());
    it.z_lo = bmin[static_cast<std::size_t>(it.best)] - dz / 2.0;
    it.z_hi = bmax[static_cast<std::size_t>(it.best)] + dz / 2.0;
    Points kept;
    kept.reserve(r.points.size());
    for (const auto& p : r.points) {
      if (p.z() > it.z_lo && p.z() < it.z_hi) kept.push_back(p);
    }
    r.points.swap(kept);
    r.z_lo = it.z_lo;
    r.z_hi = it.z_hi;
    r.history.push_back(std::move(it));
    dz *= s_.shrink;
  }
  return r;
}

}  // namespace iwm::soil_surface
