#pragma once
// Domain types of the camera: intrinsics, the organised RGB-D cloud and the ground truth of a
// simulated scene. No middleware types here; the adapter converts to and from the IDL messages.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace iwm::camera {

/// \brief Pinhole depth intrinsics (no distortion) and the valid depth range.
struct Intrinsics {
  std::uint32_t width = 640;   ///< pixels
  std::uint32_t height = 480;  ///< pixels
  double fx = 384.0;           ///< pixels
  double fy = 384.0;           ///< pixels
  double cx = 319.5;           ///< pixels
  double cy = 236.0;           ///< pixels
  double depth_min_m = 0.17;   ///< closer returns are dropped (D435 minimum Z at 640x480)
  double depth_max_m = 3.0;    ///< farther returns are dropped

  /// D435 depth intrinsics for 640x480 or 848x480; throws std::invalid_argument otherwise.
  static Intrinsics d435(std::uint32_t width, std::uint32_t height);
};

using Rgb = std::array<std::uint8_t, 3>;

/// \brief An organised (or unorganised when height == 1) cloud: xyz in the camera optical
/// frame (z forward, x right, y down), metres, NaN where the camera saw nothing; rgb registered
/// pixel by pixel (empty when the source has no colour).
struct OrganizedCloud {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<Eigen::Vector3f> xyz;
  std::vector<Rgb> rgb;

  std::size_t size() const { return xyz.size(); }
  bool has_rgb() const { return !rgb.empty(); }
  /// True when xyz has width*height points and rgb is empty or as long as xyz.
  bool valid_layout() const {
    return xyz.size() == static_cast<std::size_t>(width) * height &&
           (rgb.empty() || rgb.size() == xyz.size());
  }
};

/// \brief What the simulated scene really is (base frame, metres), for evaluation.
struct SceneTruth {
  Eigen::Vector3d soil_center = Eigen::Vector3d::Zero();  ///< g_c: pot axis at the mean soil z
  Eigen::Vector3d g_min = Eigen::Vector3d::Zero();  ///< soil point closest to the robot (min y)
  double soil_radius_m = 0.0;  ///< radius of the soil disk (inner pot wall at the soil)
  double soil_z_min_m = 0.0;   ///< lowest and highest soil height (relief)
  double soil_z_max_m = 0.0;
  double rim_z_m = 0.0;  ///< z of the pot top
  double rim_outer_radius_m = 0.0;
  Eigen::Vector2d stem_xy = Eigen::Vector2d::Zero();  ///< stem axis (x, y); NaN when no plant
  double stem_radius_m = 0.0;
  double wetness = 0.0;  ///< 0 dry (wilting point) .. 1 wet (field capacity)
};

/// \brief One capture: the cloud, the camera pose it was taken from and, for simulated
/// captures, the truth.
struct Frame {
  OrganizedCloud cloud;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();  ///< T_0^c at capture
  Intrinsics intrinsics;
  std::optional<SceneTruth> truth;
};

}  // namespace iwm::camera
