#pragma once
// Domain types of the soil-surface detection (paper section III). Points are in the base frame
// L_0 (+y towards the container, +z up), metres, unless a member says otherwise.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace iwm::soil_surface {

/// Ambiguous: a plane was fitted but it fails the checks that it is this pot's soil (a layer
/// of points under it, a soil disk far smaller than the rim, or no rim and a median away from
/// where the pot is expected): no target is given as safe.
enum class Status {
  Ok,
  NoPoints,
  NoPlane,
  Tilted,
  TooFewInliers,
  NoSafeTarget,
  BadInput,
  Ambiguous,
  /// Several views: the soil surface was found but no target has a probe path clear of the
  /// plant in the visit's occupancy map (occupied and unseen voxels are obstacles).
  NoClearPath
};

/// "ok", "no_points", "no_plane", "tilted", "too_few_inliers", "no_safe_target", "bad_input",
/// "ambiguous", "no_clear_path".
const char* to_string(Status s);

/// \brief A read-only view of float32 x/y/z inside a cloud's bytes (a PointCloud2-like
/// layout, or a std::vector<Eigen::Vector3f>). Nothing is copied. Camera optical frame.
struct CloudView {
  const std::uint8_t* data = nullptr;
  std::size_t size_bytes = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t point_step = 12;  ///< bytes per point
  std::uint32_t row_step = 0;     ///< bytes per row; 0: width * point_step
  std::uint32_t x_offset = 0;     ///< byte offsets of the float32 coordinates in a point
  std::uint32_t y_offset = 4;
  std::uint32_t z_offset = 8;

  std::size_t points() const { return static_cast<std::size_t>(width) * height; }
  /// The float32 coordinates of point (u, v); no bounds check (the layout passed check()).
  void xyz(std::uint32_t u, std::uint32_t v, float& x, float& y, float& z) const {
    const std::uint8_t* p = data + static_cast<std::uint64_t>(v) * effective_row_step() +
                            static_cast<std::uint64_t>(u) * point_step;
    std::memcpy(&x, p + x_offset, 4);
    std::memcpy(&y, p + y_offset, 4);
    std::memcpy(&z, p + z_offset, 4);
  }
  /// 64-bit: width * point_step of a hostile header must not wrap.
  std::uint64_t effective_row_step() const {
    return row_step ? row_step : static_cast<std::uint64_t>(width) * point_step;
  }
  /// Empty when the layout is consistent, else why not.
  std::string check() const;
  /// View of packed xyz points (organised width x height, or height 1).
  static CloudView from_points(const std::vector<Eigen::Vector3f>& xyz, std::uint32_t width,
                               std::uint32_t height);
};

/// \brief A read-only rgb8 image registered pixel by pixel to the cloud.
struct RgbView {
  const std::uint8_t* data = nullptr;
  std::size_t size_bytes = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t step = 0;  ///< bytes per row; 0: 3 * width
  std::uint64_t effective_step() const {
    return step ? step : 3 * static_cast<std::uint64_t>(width);
  }
  std::string check() const;
};

/// \brief What is known of the container in view.
struct PotContext {
  double table_z = 0.0;             ///< z_TT of Eq. 1
  double pot_height_m = 0.18;       ///< z_pot of Eq. 1
  double pot_top_diameter_m = 0.0;  ///< 0: unknown (the rim estimator uses its setting)
  /// Where the pot axis is expected (x, y), e.g. workstation.pot_center; NaN: unknown (then
  /// the camera's optical axis on the soil plane is used).
  Eigen::Vector2d expected_center = Eigen::Vector2d::Constant(std::nan(""));
};

struct StageTiming {
  std::string stage;
  double ms = 0.0;
};

/// \brief Appearance of the soil region in the registered RGB image (CIELAB, D65).
struct Appearance {
  std::size_t pixels = 0;            ///< 0: no image or no soil seen
  double lightness = 0.0;            ///< median L*, 0-100
  double chroma = 0.0;               ///< median C*ab
  double texture = 0.0;              ///< std of L*
  double reference_lightness = 0.0;  ///< L* of a white reference patch, 0 when none
};

/// \brief One estimate of the soil centre, the soil point closest to the robot and the probe
/// target.
struct SurfaceEstimate {
  bool valid = false;
  std::string method;                                                ///< "paper" or "rim"
  Eigen::Vector3d center = Eigen::Vector3d::Constant(std::nan(""));  ///< g_c
  Eigen::Vector3d g_min = Eigen::Vector3d::Constant(std::nan(""));
  Eigen::Vector3d target = Eigen::Vector3d::Constant(std::nan(""));
  bool target_safe = false;
  std::string target_reason;   ///< why no safe target, when !target_safe
  double soil_radius_m = 0.0;  ///< 0: unknown (paper method)
  double rim_radius_m = 0.0;   ///< fitted rim circle, 0: none
  std::size_t rim_points = 0;
};

/// \brief One iteration of the bin segmentation (Eq. 2-3), kept for plots.
struct BinIteration {
  double dz = 0.0;                  ///< bin height, m
  double z0 = 0.0;                  ///< lower edge of bin 0, m
  std::vector<std::size_t> counts;  ///< points per bin
  std::vector<double> scores;       ///< Eq. 2 score per bin
  int best = -1;
  double z_lo = 0.0;  ///< kept band after this iteration (Eq. 3)
  double z_hi = 0.0;
};

/// \brief Everything one detection produced.
struct Detection {
  Status status = Status::BadInput;
  std::string reason;
  std::string method;  ///< estimator reported in center/g_min/target
  Eigen::Vector3d center = Eigen::Vector3d::Constant(std::nan(""));
  Eigen::Vector3d g_min = Eigen::Vector3d::Constant(std::nan(""));
  Eigen::Vector3d target = Eigen::Vector3d::Constant(std::nan(""));
  /// Flange yaw about the vertical for the probe at `target` (rad, common::probe_down_rotation):
  /// the camera's side the occupancy map found clear; 0 when no map decided the target.
  double approach_yaw_rad = 0.0;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  ///< a x + b y + c z + d = 0, unit, c > 0
  std::size_t inliers = 0;
  double residual_m = 0.0;   ///< RMS distance of the inliers to the plane
  double tilt_deg = 0.0;     ///< plane normal vs +z
  SurfaceEstimate paper;     ///< the paper's method, always computed when a plane is
  SurfaceEstimate improved;  ///< the rim-circle estimator (may be invalid)
  Appearance appearance;
  /// The pixels (row-major indices) the appearance was computed on: the soil, and where the
  /// white reference label was looked for.
  std::vector<std::uint32_t> appearance_pixels, reference_pixels;
  std::vector<StageTiming> timings;  ///< per stage and "total", ms
  std::size_t input_points = 0, finite_points = 0, cropped_points = 0, filtered_points = 0,
              segmented_points = 0;
  std::vector<BinIteration> bins;
  /// The soil (cropped points within the plane's inlier distance, base frame) and the view
  /// each came from (index into the views of a multi-view detection, 0 for one view).
  std::vector<Eigen::Vector3f> soil_points;
  std::vector<std::uint8_t> soil_views;
};

}  // namespace iwm::soil_surface
