#include "iwm/soil_surface/types.hpp"

#include <string>

namespace iwm::soil_surface {

const char* to_string(Status s) {
  switch (s) {
    case Status::Ok:
      return "ok";
    case Status::NoPoints:
      return "no_points";
    case Status::NoPlane:
      return "no_plane";
    case Status::Tilted:
      return "tilted";
    case Status::TooFewInliers:
      return "too_few_inliers";
    case Status::NoSafeTarget:
      return "no_safe_target";
    case Status::BadInput:
      return "bad_input";
    case Status::Ambiguous:
      return "ambiguous";
    case Status::NoClearPath:
      return "no_clear_path";
  }
  return "bad_input";
}

std::string CloudView::check() const {
  if (width == 0 || height == 0) return "cloud is empty (width or height 0)";
  if (data == nullptr) return "cloud has no data";
  if (point_step < 12) return "point_step " + std::to_string(point_step) + " < 12";
  for (std::uint32_t off : {x_offset, y_offset, z_offset}) {
    if (static_cast<std::uint64_t>(off) + 4 > point_step)
      return "x/y/z field offset beyond point_step";
  }
  const std::uint64_t rs = effective_row_step();
  if (rs < static_cast<std::uint64_t>(width) * point_step) return "row_step < width*point_step";
  if (static_cast<std::uint64_t>(size_bytes) != rs * height) {
    return "data size " + std::to_string(size_bytes) + " != row_step*height " +
           std::to_string(rs * height);
  }
  return {};
}

CloudView CloudView::from_points(const std::vector<Eigen::Vector3f>& xyz, std::uint32_t width,
                                 std::uint32_t height) {
  CloudView v;
  v.data = reinterpret_cast<const std::uint8_t*>(xyz.data());
  v.size_bytes = xyz.size() * sizeof(Eigen::Vector3f);
  v.width = width;
  v.height = height;
  v.point_step = sizeof(Eigen::Vector3f);
  v.row_step = width * v.point_step;
  return v;
}

std::string RgbView::check() const {
  if (width == 0 || height == 0 || data == nullptr) return "image is empty";
  if (effective_step() < 3 * static_cast<std::uint64_t>(width)) return "image step < 3*width";
  if (static_cast<std::uint64_t>(size_bytes) < effective_step() * height) {
    return "image data shorter than step*height";
  }
  return {};
}

}  // namespace iwm::soil_surface
