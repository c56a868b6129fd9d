#include <cmath>
#include <cstring>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

CroppedCloud CropFilter::apply(const CloudView& cloud, const Eigen::Isometry3d& T) const {
  CroppedCloud out;
  out.input_points = cloud.points();
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float x_min = static_cast<float>(s_.x_min), x_max = static_cast<float>(s_.x_max);
  const float y_max = static_cast<float>(s_.y_max);
  const float z_lo = static_cast<float>(s_.table_z + s_.table_margin_m);
  const float z_hi = static_cast<float>(s_.table_z + s_.pot_height_m + s_.epsilon_m);
  const bool radial = s_.pot_radius_m > 0.0;
  const float r2 = static_cast<float>(s_.pot_radius_m * s_.pot_radius_m);
  const float pcx = static_cast<float>(s_.pot_center.x()),
              pcy = static_cast<float>(s_.pot_center.y());
  const std::uint64_t rs = cloud.effective_row_step();
  out.points.reserve(cloud.points() / 8);
  out.pixels.reserve(cloud.points() / 8);
  std::size_t finite = 0;
  for (std::uint32_t v = 0; v < cloud.height; ++v) {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(v) * rs;
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      const std::uint8_t* p = row + static_cast<std::size_t>(u) * cloud.point_step;
      float x, y, z;
      std::memcpy(&x, p + cloud.x_offset, 4);
      std::memcpy(&y, p + cloud.y_offset, 4);
      std::memcpy(&z, p + cloud.z_offset, 4);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      ++finite;
      const float qz = R(2, 0) * x + R(2, 1) * y + R(2, 2) * z + t.z();
      if (qz <= z_lo || qz >= z_hi) continue;
      const float qx = R(0, 0) * x + R(0, 1) * y + R(0, 2) * z + t.x();
      if (qx <= x_min || qx >= x_max) continue;
      const float qy = R(1, 0) * x + R(1, 1) * y + R(1, 2) * z + t.y();
      if (qy >= y_max) continue;
      if (radial && (qx - pcx) * (qx - pcx) + (qy - pcy) * (qy - pcy) > r2) continue;
      out.points.emplace_back(qx, qy, qz);
      out.pixels.push_back(v * cloud.width + u);
    }
  }
  out.finite_points = finite;
  return out;
}

}  // namespace iwm::soil_surface
