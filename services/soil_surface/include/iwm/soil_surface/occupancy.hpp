#pragma once
// The occupancy of one visit (OctoMap): every view's cloud inserted from its camera origin, so
// that free space is carved by ray casting; the plant above the soil, the canopy measured, and a
// probe path clear of the plant. OctoMap is used inside occupancy.cpp only.

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "iwm/soil_surface/types.hpp"

namespace iwm::soil_surface {

struct OccupancySettings {
  bool enabled = true;
  double resolution_m = 0.005;
  double max_range_m = 1.0;  ///< returns farther from the camera are not inserted
  /// Organised clouds: a return whose depth jumps by more than this to both neighbours in a
  /// row or a column is a flying pixel and is not inserted (0: off).
  double edge_filter_m = 0.01;
  /// The map's box: the expected pot axis +- this in x and y, from the table top up by
  /// box_height_m. Rays are cast only inside it (clipped where they enter and leave); free
  /// space is kept within this radius of the axis (below the rim: inside the pot).
  double box_half_width_m = 0.15;
  double box_height_m = 0.40;
  double box_below_table_m = 0.01;
  /// Occupied voxels higher than this above the soil plane are plant (below: soil relief and
  /// noise).
  double plant_min_height_m = 0.015;
  // The probe's swept volume, approached vertically from above the map: the probe (radius
  // plus margin) from the soil up, and the flange and camera body (radius around the probe
  // axis) from tool_length above the insertion depth up.
  double probe_radius_m = 0.004;
  double margin_m = 0.005;
  double tool_length_m = 0.25;     ///< flange to probe tip (arm.tool_length_m)
  double insertion_depth_m = 0.06;  ///< deepest the tip goes under the soil
  double body_radius_m = 0.04;     ///< flange body around the probe axis
  /// The camera beside the flange (camera_body_from): the footprint of its box at the
  /// probing orientation with yaw 0 is covered by a stadium, the segment camera_a..camera_b
  /// (x, y from the probe axis) widened by camera_radius_m, swept from camera_bottom_m above
  /// the probe tip (at full insertion) up. camera_radius_m 0: no camera body.
  Eigen::Vector2d camera_a = Eigen::Vector2d::Zero(), camera_b = Eigen::Vector2d::Zero();
  double camera_radius_m = 0.0;
  double camera_bottom_m = 0.0;
  /// Flange yaws about the vertical tried at each target (rad, common::probe_down_rotation),
  /// in order of preference: the probe is round, the yaw puts the camera on the free side.
  std::vector<double> approach_yaws_rad{0.0};
  double wall_clearance_m = 0.015;  ///< target from the soil disk edge
  /// A target must have soil seen within this (observed soil under it).
  double soil_support_radius_m = 0.01;
};

/// Sets the camera body of `s` from the hand-eye transform T_f^c, the flange-to-tip length
/// (s.tool_length_m) and the camera's box: `size_m` (width along the image x, height along
/// the image y, depth behind the optical origin along -z), e.g. the D435's 90 x 25 x 25 mm.
/// A zero size removes the camera body.
void set_camera_body(OccupancySettings& s, const Eigen::Isometry3d& T_flange_camera,
                     const Eigen::Vector3d& size_m);

/// \brief The canopy above the soil, measured from the map.
struct Canopy {
  double height_m = 0.0;    ///< highest plant voxel above the soil plane (at the soil centre)
  double cover_frac = 0.0;  ///< share of the pot's top disk under some plant voxel
  double volume_m3 = 0.0;   ///< occupied plant voxels x voxel volume
  std::size_t voxels = 0;
};

/// \brief A probe path chosen in the map.
struct ClearPath {
  bool found = false;
  Eigen::Vector3d target = Eigen::Vector3d::Constant(std::nan(""));
  /// Free distance around the swept volume at the target: min over the probe and the body of
  /// (distance to the nearest occupied or unknown voxel) - radius. Negative: it meets one.
  double clearance_m = -1.0;
  /// Flange yaw of the path (rad, common::probe_down_rotation): the camera's side.
  double yaw_rad = 0.0;
  /// Clearance of the target the single-view planner proposed (the preferred one), at the
  /// first of the approach yaws.
  double preferred_clearance_m = -1.0;
  std::size_t candidates = 0, clear_candidates = 0;
  std::string reason;  ///< why none, when !found
};

struct InsertStats {
  std::size_t points = 0;     ///< finite returns within range, inserted
  std::size_t flying = 0;     ///< returns left out as flying pixels
  std::size_t endpoints = 0;  ///< distinct voxels hit inside the box
  std::size_t rays = 0;       ///< distinct rays cast (endpoints + rays leaving the box)
  std::size_t free_voxels = 0;  ///< voxels this view updated as free
  double ms = 0.0;
};

/// \brief OctoMap OcTree of one visit, base frame.
class OccupancyMap {
 public:
  /// \param box_center the expected pot axis (x, y) and the table top (z)
  /// \param pot_radius_m, pot_top_z the pot's top radius and rim height: below the rim, free
  /// space is kept only inside the pot
  OccupancyMap(OccupancySettings s, const Eigen::Vector3d& box_center, double pot_radius_m,
               double pot_top_z);
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  const OccupancySettings& settings() const { return s_; }
  Eigen::Vector3d box_lo() const { return lo_; }
  Eigen::Vector3d box_hi() const { return hi_; }

  /// One view: `cloud` in the camera optical frame, T_0^c its pose. Each distinct endpoint
  /// voxel in the box is a hit; the ray to it (or through the box, for returns beyond it) is
  /// free. Call finish() after the last view.
  InsertStats insert(const CloudView& cloud, const Eigen::Isometry3d& T_base_camera);
  /// Updates the inner nodes and builds the dense state of the box the queries below use.
  void finish();

  enum class Cell : std::uint8_t { Unknown = 0, Free = 1, Occupied = 2 };
  /// State of the voxel containing p (Unknown outside the box). After finish().
  Cell cell(const Eigen::Vector3f& p) const;

  /// \param pot_radius_m the pot's top radius (the disk of cover_frac)
  /// \param pot_top_z the rim's z: outside the pot's wall, only voxels above it are plant
  Canopy canopy(const Eigen::Vector4d& plane, const Eigen::Vector2d& pot_center,
                double pot_radius_m, double pot_top_z) const;
  /// The probe target: the clear candidate on the soil disk nearest to `preferred` (the
  /// single-view planner's), ties to the larger clearance. `soil` are observed soil points
  /// (base frame) for support.
  ClearPath plan_path(const Eigen::Vector4d& plane, const Eigen::Vector2d& disk_center,
                      double disk_radius_m, const Eigen::Vector3d& preferred,
                      const std::vector<Eigen::Vector3f>& soil) const;
  /// Clearance (as ClearPath::clearance_m) of a vertical probe path at xy with the flange at
  /// `yaw_rad`.
  double clearance_at(const Eigen::Vector4d& plane, const Eigen::Vector2d& xy,
                      double yaw_rad = 0.0) const;

  /// OctoMap's binary serialisation (OcTree::writeBinaryData, maximum-likelihood), what
  /// octomap_msgs/Octomap carries in `data` with binary = true and id "OcTree".
  std::string binary() const;
  /// Writes a .bt file that octovis opens; false with `error` set when it cannot.
  bool write_bt(const std::string& path, std::string* error = nullptr) const;
  std::size_t leaf_count() const;
  std::size_t occupied_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  OccupancySettings s_;
  Eigen::Vector3d lo_, hi_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<Cell> dense_;  ///< x fastest, then y, then z
  std::vector<int> kmin_;    ///< per column (x fastest): lowest z index whose free space is kept
  bool finished_ = false;

  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * ny_ + j) * nx_ + i;
  }
  /// 2-D obstacle masks (probe column, body column, camera column) and their distance maps (m).
  struct Columns;
  Columns columns(const Eigen::Vector4d& plane) const;
  /// Clearance of the swept volume with the tip over cell (i, j) and the flange at yaw; once
  /// it is below `stop_below` the rest is not looked at (the value returned is then an upper
  /// bound, below stop_below).
  double clearance(const Columns& c, int i, int j, double yaw_rad,
                   double stop_below = -std::numeric_limits<double>::infinity()) const;
};

}  // namespace iwm::soil_surface
