#include <cmath>

#include "iwm/common/ledger.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

namespace iwm::soil_surface {

const common::Schema& soil_surface_schema() {
  static const common::Schema schema = [] {
    common::Schema s("soil_surface");
    s.add_string("method", "rim",
                 "estimator reported: paper (median of inliers, min y) or rim (pot-rim circle)",
                 {"paper", "rim"})
        .add_double("crop.epsilon_m", 0.02, "m", 0.0, 0.5, "Eq. 1: z < z_TT + z_pot + epsilon")
        .add_double("crop.y_min_m", 0.0, "m", -2.0, 2.0,
                    "points with y below this (at or behind the robot's base) are dropped; must "
                    "be below workstation.reach_m's y_max")
        .add_double("crop.table_margin_m", 0.005, "m", 0.0, 0.1,
                    "drop z < z_TT + margin (table points with noise)")
        .add_double("crop.pot_radius_m", 0.0, "m", 0.0, 2.0,
                    "keep only points this close to workstation.pot_center; 0: off (paper)")
        .add_int("crop.threads", 2, "", 1, 16,
                 "threads sharing the pass over the cloud's rows (same result for any number)")
        .add_bool("octree.enabled", true, "octree downsampling and outlier removal")
        .add_double("octree.resolution_m", 0.005, "m", 0.001, 0.1, "voxel size")
        .add_int("octree.min_points_per_voxel", 2, "", 1, 1000, "sparser voxels are dropped")
        .add_int("octree.min_neighbours", 4, "", 0, 26,
                 "voxels with fewer occupied neighbours are dropped (isolated / flying points)")
        .add_double("bins.initial_dz_m", 0.07, "m", 0.001, 1.0, "first bin height (Eq. 2)")
        .add_double("bins.shrink", 0.75, "", 0.1, 0.99, "bin height factor per iteration")
        .add_double("bins.final_dz_m", 0.01, "m", 0.001, 1.0, "stop below this bin height")
        .add_double("bins.below_top_m", 0.01, "m", -1.0, 0.5,
                    "segment only points below pot top - this (beyond the paper); < 0: off")
        .add_bool("bins.prefer_lowest", true,
                  "segment again below a plane with points under it inside the pot (leaves)")
        .add_double("plane.distance_threshold_m", 0.005, "m", 0.0005, 0.1, "RANSAC inlier band")
        .add_int("plane.max_iterations", 200, "", 1, 100000, "RANSAC iterations")
        .add_double("plane.probability", 0.99, "", 0.5, 0.99999, "RANSAC success probability")
        .add_int("plane.min_inliers", 30, "", 3, 1000000, "fewer: too_few_inliers")
        .add_double("plane.max_tilt_deg", 15.0, "deg", 0.0, 90.0, "steeper: tilted")
        .add_double("rim.band_below_m", 0.004, "m", 0.0, 0.1, "rim top points below the pot top")
        .add_double("rim.band_above_m", 0.004, "m", 0.0, 0.1, "rim top points above the pot top")
        .add_double("rim.expected_diameter_m", 0.20, "m", 0.02, 1.0,
                    "pot top diameter when the request does not give one")
        .add_double("rim.diameter_tolerance", 0.2, "", 0.0, 0.9, "relative rim radius tolerance")
        .add_int("rim.min_sectors", 12, "", 3, 72, "5-degree rim sectors on the circle needed")
        .add_int("rim.iterations", 300, "", 1, 100000, "circle RANSAC iterations")
        .add_double("rim.inlier_threshold_m", 0.002, "m", 0.0002, 0.05, "circle inlier band")
        .add_double("rim.soil_radius_quantile", 0.9, "", 0.0, 1.0,
                    "upper quantile of the per-sector outermost soil radius")
        .add_double("rim.min_soil_radius_fraction", 0.6, "", 0.0, 1.0,
                    "a soil disk under this fraction of the rim radius is a leaf layer: ambiguous")
        .add_double("rim.min_inner_fraction", 0.05, "", 0.0, 1.0,
                    "fewer plane points in the inner 0.6 of the soil disk: a ring, ambiguous")
        .add_double("target.offset_m", 0.03, "m", 0.0, 0.2, "probe target beyond g_min along +y")
        .add_double("target.step_m", 0.01, "m", 0.001, 0.1, "further steps when unsafe")
        .add_double("target.max_offset_m", 0.07, "m", 0.0, 0.3, "give up beyond this")
        .add_double("target.wall_clearance_m", 0.015, "m", 0.0, 0.1, "from the soil disk edge")
        .add_double("target.stem_clearance_m", 0.02, "m", 0.0, 0.1, "from low plant points")
        .add_double("target.obstacle_min_height_m", 0.015, "m", 0.0, 0.5,
                    "plant points: this high above the plane ...")
        .add_double("target.obstacle_max_height_m", 0.04, "m", 0.0, 1.0, "... up to this")
        .add_double("target.lateral_step_m", 0.01, "m", 0.0, 0.05,
                    "also try targets shifted in x by +-1, +-2 steps")
        .add_int("target.obstacle_min_points", 3, "", 1, 1000, "points that make an obstacle")
        .add_int("appearance.min_pixels", 30, "", 1, 1000000, "fewer soil pixels: no appearance")
        .add_int("appearance.max_pixels", 4096, "", 0, 10000000,
                 "L*/C* statistics on an even subsample of at most this many pixels; 0: all")
        .add_int("appearance.reference_min_pixels", 20, "", 1, 1000000,
                 "fewer white-patch pixels: reference_lightness 0")
        .add_double("appearance.reference_min_lightness", 50.0, "L*", 0.0, 100.0,
                    "white patch pixels are at least this light ...")
        .add_double("appearance.reference_max_chroma", 12.0, "C*ab", 0.0, 100.0,
                    "... and at most this coloured")
        .add_double("appearance.max_green_fraction", 0.5, "", 0.0, 1.0,
                    "a plane with more green pixels than this is leaves: ambiguous (1: off)")
        .add_double("appearance.green_min_a", 8.0, "", 0.0, 100.0,
                    "a pixel is green when a* < -this")
        .add_bool("occupancy.enabled", true,
                  "the visit's OctoMap occupancy map (probe path, canopy, carving)")
        .add_double("occupancy.resolution_m", 0.005, "m", 0.002, 0.05, "voxel size")
        .add_double("occupancy.max_range_m", 1.0, "m", 0.1, 10.0,
                    "returns farther from the camera are not inserted")
        .add_double("occupancy.edge_filter_m", 0.01, "m", 0.0, 0.5,
                    "a return jumping more than this to both neighbours is a flying pixel; 0: off")
        .add_double("occupancy.box_half_width_m", 0.15, "m", 0.05, 1.0,
                    "map box: pot axis +- this in x and y (free space kept within this radius)")
        .add_double("occupancy.box_height_m", 0.40, "m", 0.05, 2.0, "map box above the table")
        .add_bool("occupancy.carve", true,
                  "several views: leave out soil points whose voxel other views saw through")
        .add_double("occupancy.plant_min_height_m", 0.015, "m", 0.0, 0.2,
                    "occupied voxels this high above the soil plane are plant")
        .add_double("occupancy.probe_radius_m", 0.004, "m", 0.0, 0.05, "probe shaft radius")
        .add_double("occupancy.margin_m", 0.005, "m", 0.0, 0.1,
                    "a path is clear with at least this free around the probe and the body")
        .add_double("occupancy.tool_length_m", 0.25, "m", 0.01, 1.0,
                    "flange to probe tip (as arm.tool_length_m)")
        .add_double("occupancy.insertion_depth_m", 0.06, "m", 0.0, 0.3,
                    "deepest the tip goes under the soil (the body's lowest point above it)")
        .add_double("occupancy.body_radius_m", 0.04, "m", 0.0, 0.3,
                    "flange body about the probe axis; 0: the probe only")
        .add_double_list("occupancy.camera_body_m", {0.09, 0.025, 0.025}, "m", 3, 0.0, 0.5,
                         "the camera's box beside the flange (width along the image x, height "
                         "along y, depth behind the optical origin; placed by "
                         "workstation.hand_eye_T_flange_camera); 0 0 0: no camera body")
        .add_double_list("occupancy.approach_yaws_deg", {0, 45, -45, 90, 135, 180},
                         "deg", std::nullopt, -180.0, 180.0,
                         "flange yaws about the vertical tried at each target, preferred first "
                         "(the probe is round: the yaw puts the camera on the free side; each must be "
                         "reachable, the Panda's joint 7 leaves out -90 and -135)")
        .add_double("occupancy.wall_clearance_m", 0.015, "m", 0.0, 0.1,
                    "target from the soil disk's edge")
        .add_double("occupancy.soil_support_radius_m", 0.01, "m", 0.0, 0.05,
                    "a target needs observed soil this close")
        .add_string("occupancy.maps_dir", "auto",
                    "each container's latest map as <container>.bt (octovis); auto = "
                    "$XDG_STATE_HOME/iwm/octomaps, else /tmp/iwm-state-<uid>/octomaps; \"\": off")
        .add_bool("occupancy.single_view_uses_map", false,
                  "one view: the map's clear path decides (false: the single-view target stands "
                  "and the map reports its clearance)")
        .add_int("service.max_pending_requests", 256, "", 1, 100000,
                 "capture requests remembered for matching clouds");
    common::add_ledger_keys(s, "soil_surface.db");
    return s;
  }();
  return schema;
}

PipelineSettings settings_from(const common::Params& p, const common::Workstation& ws) {
  PipelineSettings s;
  s.method = p.get_string("method");
  s.crop.x_min = ws.reach_x_min;
  s.crop.x_max = ws.reach_x_max;
  s.crop.y_max = ws.reach_y_max;
  s.crop.table_z = ws.table_z;
  s.crop.pot_center = ws.pot_center;
  s.crop.epsilon_m = p.get_double("crop.epsilon_m");
  s.crop.y_min = p.get_double("crop.y_min_m");
  if (s.crop.y_min >= s.crop.y_max) {
    throw common::ConfigError("soil_surface.crop.y_min_m",
                              "must be below the workstation's reach y_max (" +
                                  std::to_string(s.crop.y_max) + " m)");
  }
  s.crop.table_margin_m = p.get_double("crop.table_margin_m");
  s.crop.pot_radius_m = p.get_double("crop.pot_radius_m");
  s.crop.threads = static_cast<int>(p.get_int("crop.threads"));
  s.octree.enabled = p.get_bool("octree.enabled");
  s.octree.resolution_m = p.get_double("octree.resolution_m");
  s.octree.min_points_per_voxel = static_cast<int>(p.get_int("octree.min_points_per_voxel"));
  s.octree.min_neighbours = static_cast<int>(p.get_int("octree.min_neighbours"));
  s.bins.initial_dz_m = p.get_double("bins.initial_dz_m");
  s.bins.shrink = p.get_double("bins.shrink");
  s.bins.final_dz_m = p.get_double("bins.final_dz_m");
  s.bins.below_top_m = p.get_double("bins.below_top_m");
  s.bins.prefer_lowest = p.get_bool("bins.prefer_lowest");
  if (s.bins.final_dz_m > s.bins.initial_dz_m) {
    throw common::ConfigError("soil_surface.bins.final_dz_m", "must not exceed bins.initial_dz_m");
  }
  s.plane.distance_threshold_m = p.get_double("plane.distance_threshold_m");
  s.plane.max_iterations = static_cast<int>(p.get_int("plane.max_iterations"));
  s.plane.probability = p.get_double("plane.probability");
  s.plane.min_inliers = static_cast<std::size_t>(p.get_int("plane.min_inliers"));
  s.plane.max_tilt_deg = p.get_double("plane.max_tilt_deg");
  s.rim.band_below_m = p.get_double("rim.band_below_m");
  s.rim.band_above_m = p.get_double("rim.band_above_m");
  s.rim.expected_diameter_m = p.get_double("rim.expected_diameter_m");
  s.rim.diameter_tolerance = p.get_double("rim.diameter_tolerance");
  s.rim.min_sectors = static_cast<std::size_t>(p.get_int("rim.min_sectors"));
  s.rim.iterations = static_cast<int>(p.get_int("rim.iterations"));
  s.rim.inlier_threshold_m = p.get_double("rim.inlier_threshold_m");
  s.rim.soil_radius_quantile = p.get_double("rim.soil_radius_quantile");
  s.rim.min_soil_radius_fraction = p.get_double("rim.min_soil_radius_fraction");
  s.rim.min_inner_fraction = p.get_double("rim.min_inner_fraction");
  s.target.offset_m = p.get_double("target.offset_m");
  s.target.step_m = p.get_double("target.step_m");
  s.target.max_offset_m = p.get_double("target.max_offset_m");
  if (s.target.max_offset_m < s.target.offset_m) {
    throw common::ConfigError("soil_surface.target.max_offset_m", "must be >= target.offset_m");
  }
  s.target.wall_clearance_m = p.get_double("target.wall_clearance_m");
  s.target.stem_clearance_m = p.get_double("target.stem_clearance_m");
  s.target.obstacle_min_height_m = p.get_double("target.obstacle_min_height_m");
  s.target.obstacle_max_height_m = p.get_double("target.obstacle_max_height_m");
  s.target.lateral_step_m = p.get_double("target.lateral_step_m");
  s.target.obstacle_min_points = static_cast<std::size_t>(p.get_int("target.obstacle_min_points"));
  s.appearance.min_pixels = static_cast<std::size_t>(p.get_int("appearance.min_pixels"));
  s.appearance.max_pixels = static_cast<std::size_t>(p.get_int("appearance.max_pixels"));
  s.appearance.reference_min_pixels =
      static_cast<std::size_t>(p.get_int("appearance.reference_min_pixels"));
  s.appearance.reference_min_lightness = p.get_double("appearance.reference_min_lightness");
  s.appearance.reference_max_chroma = p.get_double("appearance.reference_max_chroma");
  s.appearance.max_green_fraction = p.get_double("appearance.max_green_fraction");
  s.appearance.green_min_a = p.get_double("appearance.green_min_a");
  return s;
}

MultiViewSettings multiview_settings_from(const common::Params& p, const common::Workstation& ws) {
  MultiViewSettings m;
  auto& o = m.occupancy;
  o.enabled = p.get_bool("occupancy.enabled");
  o.resolution_m = p.get_double("occupancy.resolution_m");
  o.max_range_m = p.get_double("occupancy.max_range_m");
  o.edge_filter_m = p.get_double("occupancy.edge_filter_m");
  o.box_half_width_m = p.get_double("occupancy.box_half_width_m");
  o.box_height_m = p.get_double("occupancy.box_height_m");
  m.carve = p.get_bool("occupancy.carve");
  o.plant_min_height_m = p.get_double("occupancy.plant_min_height_m");
  o.probe_radius_m = p.get_double("occupancy.probe_radius_m");
  o.margin_m = p.get_double("occupancy.margin_m");
  o.tool_length_m = p.get_double("occupancy.tool_length_m");
  o.insertion_depth_m = p.get_double("occupancy.insertion_depth_m");
  o.body_radius_m = p.get_double("occupancy.body_radius_m");
  const auto& cam = p.get_double_list("occupancy.camera_body_m");
  set_camera_body(o, ws.T_flange_camera, Eigen::Vector3d(cam[0], cam[1], cam[2]));
  o.approach_yaws_rad.clear();
  for (const double deg : p.get_double_list("occupancy.approach_yaws_deg")) {
    o.approach_yaws_rad.push_back(deg * M_PI / 180.0);
  }
  if (o.approach_yaws_rad.empty()) {
    throw common::ConfigError("soil_surface.occupancy.approach_yaws_deg",
                              "needs at least one yaw (0: the probe-down default)");
  }
  o.wall_clearance_m = p.get_double("occupancy.wall_clearance_m");
  o.soil_support_radius_m = p.get_double("occupancy.soil_support_radius_m");
  m.single_view_uses_map = p.get_bool("occupancy.single_view_uses_map");
  if (o.box_half_width_m < 2.0 * o.resolution_m || o.box_height_m < 2.0 * o.resolution_m) {
    throw common::ConfigError("soil_surface.occupancy.box_half_width_m",
                              "the map box must span at least two voxels");
  }
  // The box is also held densely (5 bytes a voxel): bound it.
  const double voxels = std::pow(2.0 * o.box_half_width_m / o.resolution_m, 2.0) *
                        (o.box_height_m / o.resolution_m);
  if (voxels > 16e6) {
    throw common::ConfigError(
        "soil_surface.occupancy.resolution_m",
        "the map box would hold " + std::to_string(static_cast<long long>(voxels)) +
            " voxels (more than 16 million): a coarser resolution or a smaller box");
  }
  return m;
}

}  // namespace iwm::soil_surface
