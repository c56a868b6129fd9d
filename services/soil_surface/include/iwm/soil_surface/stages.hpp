#pragma once
// The stages of the soil-surface pipeline (DESIGN.md steps 2-6), each a class with typed
// settings. PCL is used inside octree_filter.cpp and plane_fitter.cpp only.

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "iwm/soil_surface/types.hpp"

namespace iwm::soil_surface {

using Points = std::vector<Eigen::Vector3f>;

// ---------------------------------------------------------------------------------------------
/// \brief Transform to the base frame and Eq. 1 crop, in one pass over the raw floats.
struct CropSettings {
  double x_min = -0.35;  ///< reach box, base frame, m
  double x_max = 0.35;
  double y_max = 0.85;
  /// Lower bound in y (the paper's crop has none): points behind this (towards and past the
  /// robot's base) are not the pot, and an unbounded box would let one crafted point stretch
  /// the octree past its key range.
  double y_min = 0.0;
  double table_z = 0.0;           ///< z_TT, m
  double pot_height_m = 0.18;     ///< z_pot, m
  double epsilon_m = 0.02;        ///< above the pot top, m (Eq. 1)
  double table_margin_m = 0.005;  ///< also drop z < z_TT + this: table points with noise, m
  /// Optional horizontal radius about `pot_center` (0: off, the paper's crop).
  double pot_radius_m = 0.0;
  Eigen::Vector2d pot_center{0.0, 0.55};
  /// Threads that share the pass over the rows (1: the calling thread only). The output is
  /// the same for any number: each thread takes a contiguous band of rows, in order.
  int threads = 1;
};

struct CroppedCloud {
  Points points;                      ///< E_0, base frame
  std::vector<std::uint32_t> pixels;  ///< index of each point in the input cloud
  std::size_t input_points = 0;
  std::size_t finite_points = 0;
};

class CropFilter {
 public:
  explicit CropFilter(CropSettings s = {}) : s_(s) {}
  const CropSettings& settings() const { return s_; }
  /// \param cloud camera optical frame; must pass cloud.check()
  /// \param T_base_camera T_0^c = T_0^f(q) T_f^c
  CroppedCloud apply(const CloudView& cloud, const Eigen::Isometry3d& T_base_camera) const;

 private:
  /// Rows [v_begin, v_end) only; input_points is left 0.
  CroppedCloud apply_rows(const CloudView& cloud, const Eigen::Isometry3d& T_base_camera,
                          std::uint32_t v_begin, std::uint32_t v_end) const;
  CropSettings s_;
};

// ---------------------------------------------------------------------------------------------
/// \brief PCL octree voxel filter: voxel centroids, without voxels that have too few points
/// or too few occupied neighbours (isolated and flying points).
struct OctreeSettings {
  bool enabled = true;
  double resolution_m = 0.005;
  int min_points_per_voxel = 2;
  int min_neighbours = 4;  ///< occupied voxels among the 26 around
};

struct FilteredCloud {
  Points points;           ///< voxel centroids, base frame
  Points kept;             ///< the input points of the kept voxels (not downsampled)
  std::size_t voxels = 0;  ///< occupied before removal
  std::size_t removed_voxels = 0;
};

class OctreeFilter {
 public:
  explicit OctreeFilter(OctreeSettings s = {}) : s_(s) {}
  const OctreeSettings& settings() const { return s_; }
  FilteredCloud apply(const Points& points) const;

 private:
  OctreeSettings s_;
};

// ---------------------------------------------------------------------------------------------
/// \brief The paper's iterative bin segmentation (Eq. 2-3).
struct BinSettings {
  double initial_dz_m = 0.07;
  double shrink = 0.75;      ///< dz <- dz * shrink after each iteration
  double final_dz_m = 0.01;  ///< stop once dz drops below this
  /// Beyond the paper: soil lies below the rim, so points above z_top - this are left out of
  /// the segmentation (the rim top and flat leaves over it otherwise win the score).
  /// Negative: off (the paper's Eq. 1 set as is).
  double below_top_m = 0.01;
  /// Beyond the paper: when points lie more than 1.5 cm under the chosen plane inside the pot,
  /// the plane is leaves; segment again below it (up to 3 times).
  bool prefer_lowest = true;
};

struct BinResult {
  Points points;                  ///< E_k
  double z_lo = 0.0, z_hi = 0.0;  ///< final band
  std::vector<BinIteration> history;
};

class BinSegmentation {
 public:
  explicit BinSegmentation(BinSettings s = {}) : s_(s) {}
  const BinSettings& settings() const { return s_; }
  BinResult apply(const Points& points) const;
  /// Eq. 2 scores of a histogram (neighbours beyond the ends count 0).
  static std::vector<double> scores(const std::vector<std::size_t>& counts);

 private:
  BinSettings s_;
};

// ---------------------------------------------------------------------------------------------
/// \brief PCL RANSAC plane (SACSegmentation, SACMODEL_PLANE) and its quality.
struct PlaneSettings {
  double distance_threshold_m = 0.005;
  int max_iterations = 200;
  double probability = 0.99;
  bool optimize_coefficients = true;
  std::size_t min_inliers = 30;
  double max_tilt_deg = 15.0;
};

struct PlaneFit {
  bool found = false;
  Eigen::Vector4d coeffs = Eigen::Vector4d::Zero();  ///< unit normal with c > 0
  std::vector<int> inliers;                          ///< indices into the fitted points
  double residual_rms_m = 0.0;
  double tilt_deg = 0.0;
};

class PlaneFitter {
 public:
  explicit PlaneFitter(PlaneSettings s = {}) : s_(s) {}
  const PlaneSettings& settings() const { return s_; }
  PlaneFit fit(const Points& points) const;

 private:
  PlaneSettings s_;
};

/// Signed distance of p above the plane (along its normal, c > 0 so "up").
double plane_distance(const Eigen::Vector4d& plane, const Eigen::Vector3d& p);
/// z of the plane at (x, y).
double plane_z(const Eigen::Vector4d& plane, double x, double y);

// ---------------------------------------------------------------------------------------------
/// \brief Probe target selection and its safety checks (soil, wall, stem).
struct TargetSettings {
  double offset_m = 0.03;  ///< along +y from g_min (paper)
  double step_m = 0.01;    ///< further steps when the first target is unsafe
  double max_offset_m = 0.07;
  double wall_clearance_m = 0.015;       ///< from the soil disk edge (when the disk is known)
  double stem_clearance_m = 0.02;        ///< horizontal, from any low plant point
  double obstacle_min_height_m = 0.015;  ///< plant band above the plane: [min, max]
  double obstacle_max_height_m = 0.04;
  double lateral_step_m = 0.01;  ///< also try targets shifted in x by +-1, +-2 steps
  std::size_t obstacle_min_points = 3;
  double soil_support_radius_m = 0.015;  ///< paper method: observed soil this close
};

class TargetPlanner {
 public:
  explicit TargetPlanner(TargetSettings s = {}) : s_(s) {}
  const TargetSettings& settings() const { return s_; }
  /// Fills est.target / target_safe / target_reason from est.g_min.
  /// \param disk_center/disk_radius the soil disk (radius 0: unknown)
  /// \param obstacles points above the plane (base frame); \param soil observed soil points
  void plan(SurfaceEstimate& est, const Eigen::Vector4d& plane, const Points& obstacles,
            const Points& soil) const;

 private:
  TargetSettings s_;
};

// ---------------------------------------------------------------------------------------------
/// \brief The paper's estimate: g_c = per-axis median of the inliers, g_min = g_c with y the
/// minimum inlier y.
SurfaceEstimate paper_estimate(const Points& inliers);

/// \brief Beyond the paper: the pot rim (a circle at the known pot top) gives the pot axis;
/// the soil disk radius comes from the far, unoccluded soil; g_c is the axis at the soil z,
/// g_min the disk's near edge.
struct RimSettings {
  double band_below_m = 0.004;  ///< rim top points: z in [z_top - below, z_top + above]
  double band_above_m = 0.004;
  double expected_diameter_m = 0.20;  ///< used when PotContext has no diameter
  double diameter_tolerance = 0.2;    ///< relative
  std::size_t min_sectors = 12;       ///< 5-degree sectors on the rim circle needed
  int iterations = 300;
  double inlier_threshold_m = 0.002;
  double soil_radius_quantile = 0.9;
  double cluster_cell_m = 0.01;  ///< soil clustering grid (picks this pot, not a neighbour)
  /// A soil disk smaller than this fraction of the rim radius is not the soil surface (a
  /// leaf layer): status ambiguous.
  double min_soil_radius_fraction = 0.6;
  /// Soil is a disk: when fewer than this fraction of the plane's points inside the soil radius
  /// lie within 0.6 of it, the "soil" is a ring (a slice of the pot's inner wall): ambiguous.
  double min_inner_fraction = 0.05;
};

class RimEstimator {
 public:
  explicit RimEstimator(RimSettings s = {}) : s_(s) {}
  const RimSettings& settings() const { return s_; }
  /// \param cropped E_0 \param soil plane inliers (soil) \param plane the soil plane
  /// \param hint where the pot is expected (x, y): the soil cluster nearest to it is used
  SurfaceEstimate estimate(const Points& cropped, const Points& soil, const Eigen::Vector4d& plane,
                           const PotContext& pot, const Eigen::Vector2d& hint) const;

  struct Circle {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    double r = 0.0;
    std::size_t inliers = 0;
  };
  /// RANSAC + least-squares circle in x/y with r in [r_min, r_max]; nullopt when none.
  std::optional<Circle> fit_circle(const std::vector<Eigen::Vector2d>& xy, double r_min,
                                   double r_max, std::uint64_t seed = 1) const;
  /// Points of the largest 8-connected cluster on a grid of cluster_cell_m (x/y).
  Points largest_cluster(const Points& pts) const;
  /// The cluster (of at least a tenth of the largest) whose centroid is nearest to xy.
  Points nearest_cluster(const Points& pts, const Eigen::Vector2d& xy) const;

 private:
  RimSettings s_;
};

// ---------------------------------------------------------------------------------------------
/// \brief CIELAB statistics of the soil pixels (OpenCV).
struct AppearanceSettings {
  std::size_t min_pixels = 30;
  std::size_t max_pixels = 4096;  ///< statistics on an even subsample of at most this; 0: all
  /// White reference patch (a label on the pot wall facing the camera): candidate pixels
  /// brighter than this L* and less coloured than this C* count; fewer than
  /// reference_min_pixels: not seen (reference_lightness 0).
  std::size_t reference_min_pixels = 20;
  double reference_min_lightness = 50.0;
  double reference_max_chroma = 12.0;
  /// A plane whose pixels are mostly green (a* below -green_min_a) is a layer of leaves, not
  /// the soil: more than this fraction and the detection is ambiguous (1: off).
  double max_green_fraction = 0.5;
  double green_min_a = 8.0;
};

/// OpenCV builds its colour tables on the first conversion (~0.3 s); call once up front so
/// the first frame's timing is not charged for it.
void warm_up_colour_conversion();

class AppearanceExtractor {
 public:
  explicit AppearanceExtractor(AppearanceSettings s = {}) : s_(s) {}
  /// \param pixels indices (row-major) of soil pixels in `image`
  Appearance compute(const RgbView& image, const std::vector<std::uint32_t>& pixels) const;
  /// Median L* of the bright, achromatic pixels among `candidates` (where the reference patch
  /// can be: the outer pot wall below the rim, near side); 0 when too few.
  double reference_lightness(const RgbView& image,
                             const std::vector<std::uint32_t>& candidates) const;
  /// Fraction of `pixels` (an even subsample of at most `max_pixels`) that are green: a* <
  /// -green_min_a. 0 when the image is unusable or no pixel is in it.
  double green_fraction(const RgbView& image, const std::vector<std::uint32_t>& pixels,
                        std::size_t max_pixels = 512) const;

 private:
  AppearanceSettings s_;
};

}  // namespace iwm::soil_surface
