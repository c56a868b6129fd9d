#pragma once
// The whole soil-surface detection: crop -> octree -> bins -> RANSAC -> estimates -> target
// -> appearance, with per-stage timings and a status that says why when it fails.

#include <functional>
#include <string>
#include <vector>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

struct PipelineSettings {
  CropSettings crop;
  OctreeSettings octree;
  BinSettings bins;
  PlaneSettings plane;
  RimSettings rim;
  TargetSettings target;
  AppearanceSettings appearance;
  /// Estimator reported in Detection::center/g_min/target: "paper" or "rim" (falls back to
  /// "paper" when the rim is not found). Both are always in Detection::paper / ::improved.
  std::string method = "rim";
};

/// \brief One view of a visit: a cloud in its camera's optical frame, the camera pose T_0^c at
/// its capture and, optionally, the registered image.
struct ViewInput {
  CloudView cloud;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  const RgbView* rgb = nullptr;
};

/// Which cropped points (base frame) to keep before the octree filter; empty: all.
using PointFilter = std::function<bool(const Eigen::Vector3f&)>;

class SoilSurfacePipeline {
 public:
  explicit SoilSurfacePipeline(PipelineSettings s = {});
  const PipelineSettings& settings() const { return s_; }

  /// \param cloud camera optical frame (or base frame with an identity pose)
  /// \param T_base_camera T_0^c; must be rigid and finite, else status bad_input
  /// \param pot table height and pot height (override crop.table_z / pot_height_m)
  /// \param rgb registered image (same width x height as the cloud) or nullptr
  Detection detect(const CloudView& cloud, const Eigen::Isometry3d& T_base_camera,
                   const PotContext& pot, const RgbView* rgb = nullptr) const;

  /// Several views of one container: each cropped in its own pose, the union segmented and
  /// fitted as one cloud. The appearance and the camera-axis hint are the first view's (the
  /// observation pose). One view is exactly detect(cloud, T, pot, rgb).
  /// \param keep drops cropped points it returns false for (e.g. voxels that another view's
  /// rays carved free in the occupancy map)
  Detection detect(const std::vector<ViewInput>& views, const PotContext& pot,
                   const PointFilter& keep = {}) const;

 private:
  PipelineSettings s_;
};

/// True when the 3x3 part is a rotation (to tol) and everything is finite.
bool is_rigid(const Eigen::Matrix4d& T, double tol = 1e-4);

}  // namespace iwm::soil_surface
