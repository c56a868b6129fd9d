#include <algorithm>
#include <cmath>
#include <future>
#include <system_error>
#include <vector>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

namespace {
struct RowBand {
  std::uint32_t v0, v1;  ///< rows [v0, v1)
};
}  // namespace

CroppedCloud CropFilter::apply(const CloudView& cloud, const Eigen::Isometry3d& T) const {
  const int k = std::clamp<int>(s_.threads, 1, static_cast<int>(std::max(1u, cloud.height)));
  if (k == 1) {
    CroppedCloud out = apply_rows(cloud, T, 0, cloud.height);
    out.input_points = cloud.points();
    return out;
  }
  // Bands of rows for k - 1 helper threads and this one; joined in row order, so the result
  // is the single-threaded one.
  std::vector<RowBand> bands;
  for (int i = 0; i < k; ++i) {
    bands.push_back({static_cast<std::uint32_t>(std::uint64_t{cloud.height} * i / k),
                     static_cast<std::uint32_t>(std::uint64_t{cloud.height} * (i + 1) / k)});
  }
  auto band = [&](std::size_t i) { return apply_rows(cloud, T, bands[i].v0, bands[i].v1); };
  std::vector<std::future<CroppedCloud>> helpers;
  for (std::size_t i = 1; i < bands.size(); ++i) {
    try {
      helpers.push_back(std::async(std::launch::async, band, i));
    } catch (const std::system_error&) {
      // No thread to be had (a process limit): this thread does the band when it gets there.
      helpers.push_back(std::async(std::launch::deferred, band, i));
    }
  }
  CroppedCloud out = band(0);
  for (auto& h : helpers) {
    CroppedCloud part = h.get();
    out.points.insert(out.points.end(), part.points.begin(), part.points.end());
    out.pixels.insert(out.pixels.end(), part.pixels.begin(), part.pixels.end());
    out.finite_points += part.finite_points;
  }
  out.input_points = cloud.points();
  return out;
}

CroppedCloud CropFilter::apply_rows(const CloudView& cloud, const Eigen::Isometry3d& T,
                                    std::uint32_t v_begin, std::uint32_t v_end) const {
  CroppedCloud out;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float x_min = static_cast<float>(s_.x_min), x_max = static_cast<float>(s_.x_max);
  const float y_max = static_cast<float>(s_.y_max);
  const float y_min = static_cast<float>(s_.y_min);
  const float z_lo = static_cast<float>(s_.table_z + s_.table_margin_m);
  const float z_hi = static_cast<float>(s_.table_z + s_.pot_height_m + s_.epsilon_m);
  const bool radial = s_.pot_radius_m > 0.0;
  const float r2 = static_cast<float>(s_.pot_radius_m * s_.pot_radius_m);
  const float pcx = static_cast<float>(s_.pot_center.x()),
              pcy = static_cast<float>(s_.pot_center.y());
  const std::size_t rows = v_end - v_begin;
  out.points.reserve(rows * cloud.width / 8);
  out.pixels.reserve(rows * cloud.width / 8);
  std::size_t finite = 0;
  for (std::uint32_t v = v_begin; v < v_end; ++v) {
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      float x, y, z;
      cloud.xyz(u, v, x, y, z);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      ++finite;
      const float qz = R(2, 0) * x + R(2, 1) * y + R(2, 2) * z + t.z();
      if (qz <= z_lo || qz >= z_hi) continue;
      const float qx = R(0, 0) * x + R(0, 1) * y + R(0, 2) * z + t.x();
      if (qx <= x_min || qx >= x_max) continue;
      const float qy = R(1, 0) * x + R(1, 1) * y + R(1, 2) * z + t.y();
      if (qy >= y_max || qy <= y_min) continue;
      if (radial && (qx - pcx) * (qx - pcx) + (qy - pcy) * (qy - pcy) > r2) continue;
      out.points.emplace_back(qx, qy, qz);
      out.pixels.push_back(v * cloud.width + u);
    }
  }
  out.finite_points = finite;
  return out;
}

}  // namespace iwm::soil_surface
