#pragma once
// The perception of one visit from K views (issue 13): the views into one OctoMap occupancy
// map, the soil surface from the union of the views (points the map carved free left out), how
// much of the soil disk each view saw, a probe path clear of the plant and the canopy.

#include <memory>
#include <vector>

#include "iwm/soil_surface/occupancy.hpp"
#include "iwm/soil_surface/pipeline.hpp"

namespace iwm::soil_surface {

struct MultiViewSettings {
  OccupancySettings occupancy;
  /// Leave out cropped points whose voxel the map holds free (flying pixels other views'
  /// rays went through).
  bool carve = true;
  /// With one view the single-view planner's target stands (today's behaviour) and the map
  /// only reports its clearance; with several the map's clear path decides. true: the map
  /// decides with one view too.
  bool single_view_uses_map = false;
  /// Grid of the soil_seen_frac measure, m.
  double seen_cell_m = 0.005;
};

struct ViewReport {
  std::size_t points = 0;       ///< returns inserted into the map
  double soil_seen_frac = 0.0;  ///< share of the soil disk this view has soil points on
  InsertStats insert;
};

struct MultiViewDetection {
  Detection detection;  ///< the union's; target and status from the clear path (see settings)
  std::vector<ViewReport> views;
  double soil_seen_frac = 0.0;  ///< of the union
  ClearPath path;
  /// Clearance at the reported target (m): the path's, or the single-view target's in the map.
  double clearance_m = -1.0;
  Canopy canopy;
  std::vector<StageTiming> timings;  ///< "occupancy_insert", "occupancy_finish", "detect",
                                     ///< "path", "canopy", "total"
  std::shared_ptr<const OccupancyMap> map;
};

class MultiViewPerception {
 public:
  MultiViewPerception(PipelineSettings pipeline, MultiViewSettings s = {});
  const SoilSurfacePipeline& pipeline() const { return pipeline_; }
  const MultiViewSettings& settings() const { return s_; }

  MultiViewDetection detect(const std::vector<ViewInput>& views, const PotContext& pot) const;

  /// Share of the disk (centre, radius) on a grid of `cell_m` that holds a point of `pts`
  /// (those with views[i] == view, or all when view < 0).
  static double disk_seen_fraction(const std::vector<Eigen::Vector3f>& pts,
                                   const std::vector<std::uint8_t>& views, int view,
                                   const Eigen::Vector2d& center, double radius, double cell_m);

 private:
  SoilSurfacePipeline pipeline_;
  MultiViewSettings s_;
};

}  // namespace iwm::soil_surface
