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

/// \brief A leaf of the simulated plant: a flattened ellipsoid (base frame).
struct LeafTruth {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns: local axes in the base frame
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();  ///< half length, half width, half thickness
  /// True when q (base frame) lies inside the ellipsoid.
  bool contains(const Eigen::Vector3d& q) const;
};

/// \brief The true geometry of the simulated plant (the renderer's own model), so that a probe
/// path or a canopy measurement can be scored.
struct PlantTruth {
  bool present = false;
  Eigen::Vector2d stem_xy = Eigen::Vector2d::Zero();  ///< vertical stem cylinder
  double stem_radius_m = 0.0;
  double stem_z_lo = 0.0, stem_z_hi = 0.0;
  std::vector<LeafTruth> leaves;

  /// Points filling the stem and every leaf on a grid of about `spacing_m` (each leaf's own
  /// axes, at least 2 points through its thickness): what the scoring below works on.
  std::vector<Eigen::Vector3d> sample(double spacing_m = 0.0015) const;
  /// Smallest horizontal distance from the vertical line through `xy` to a plant point with
  /// z in [z_lo, z_hi] (of `samples`); +inf when there is none.
  static double horizontal_clearance(const std::vector<Eigen::Vector3d>& samples,
                                     const Eigen::Vector2d& xy, double z_lo, double z_hi);
  /// Highest plant point (z); -inf without a plant.
  double top_z() const;
  /// Share of the disk (centre, radius) over which some plant point lies, seen from above
  /// (grid of `cell_m`).
  static double cover_fraction(const std::vector<Eigen::Vector3d>& samples,
                               const Eigen::Vector2d& center, double radius, double cell_m = 0.002);
  /// Volume of the stem above z_from and of the leaves, m^3 (analytic).
  double volume_m3(double z_from) const;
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
  PlantTruth plant;  ///< the whole plant (stem and leaves)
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
