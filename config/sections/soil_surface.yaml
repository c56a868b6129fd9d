# Soil-surface service (iwm_soil_surface). Defaults equal the schema in
# services/soil_surface/src/core/soil_surface_config.cpp. The reach box (Eq. 1), table height
# and pot centre come from the `workstation` section.
soil_surface:
  method: rim                    # paper | rim (reported estimate; both are always computed)
  crop:
    epsilon_m: 0.02              # m, Eq. 1: z < z_TT + z_pot + epsilon
    y_min_m: 0.0                 # m, drop y below (the robot's side; Eq. 1 has no lower bound)
    table_margin_m: 0.005        # m, also drop z < z_TT + margin
    pot_radius_m: 0.0            # m about workstation.pot_center, 0: off (paper)
    threads: 2                   # threads sharing the pass over the rows (same result for any)
  octree:
    enabled: true
    resolution_m: 0.005          # m voxel
    min_points_per_voxel: 2
    min_neighbours: 4            # of 26
  bins:                          # Eq. 2-3
    initial_dz_m: 0.07
    shrink: 0.75
    final_dz_m: 0.01
    below_top_m: 0.01            # m, segment only below pot top - this (beyond the paper); < 0: off
    prefer_lowest: true          # segment again below a plane with points under it (leaves)
  plane:                         # PCL RANSAC
    distance_threshold_m: 0.005
    max_iterations: 200
    probability: 0.99
    min_inliers: 30
    max_tilt_deg: 15.0
  rim:                           # improved estimator: pot rim circle
    band_below_m: 0.004          # m, rim top points: |z - pot top| band
    band_above_m: 0.004
    expected_diameter_m: 0.20    # m, when the request does not give the pot diameter
    diameter_tolerance: 0.2
    min_sectors: 12              # of 72 five-degree sectors
    iterations: 300
    inlier_threshold_m: 0.002
    soil_radius_quantile: 0.9
    min_soil_radius_fraction: 0.6  # soil disk under this x rim radius: leaf layer (ambiguous)
    min_inner_fraction: 0.05       # fewer plane points in the inner 0.6 of the disk: a ring (the wall)
  target:                        # probe target = g_min + offset along +y, checked
    offset_m: 0.03
    step_m: 0.01
    max_offset_m: 0.07
    wall_clearance_m: 0.015
    stem_clearance_m: 0.02
    obstacle_min_height_m: 0.015
    obstacle_max_height_m: 0.04
    lateral_step_m: 0.01         # m, also try x shifts of +-1, +-2 steps
    obstacle_min_points: 3
  appearance:
    min_pixels: 30
    max_pixels: 4096             # L*/C* on an even subsample of at most this many; 0: all
    reference_min_pixels: 20     # white reference label on the pot wall: fewer pixels, L* ref 0
    reference_min_lightness: 50.0  # L*
    reference_max_chroma: 12.0     # C*ab
    max_green_fraction: 0.5      # plane with more green (a* < -green_min_a) pixels: leaves, ambiguous
    green_min_a: 8.0
  occupancy:                     # the visit's OctoMap map from all its views (issue 13)
    enabled: true
    resolution_m: 0.005          # m voxel
    max_range_m: 1.0             # m, farther returns are not inserted
    edge_filter_m: 0.01          # m, depth jump to both neighbours: a flying pixel; 0: off
    box_half_width_m: 0.15       # m, map box about the pot axis (free space within this radius)
    box_height_m: 0.40           # m above the table
    carve: true                  # several views: drop soil points other views saw through
    plant_min_height_m: 0.015    # m above the soil plane: plant
    probe_radius_m: 0.004        # m, probe shaft
    margin_m: 0.005              # m free around the probe and the body for a clear path
    tool_length_m: 0.25          # m, flange to probe tip (as arm.tool_length_m)
    insertion_depth_m: 0.06      # m, deepest the tip goes (the body's lowest point above it)
    body_radius_m: 0.04          # m, flange body about the probe axis; 0: probe only
    camera_body_m: [0.09, 0.025, 0.025]  # m, the D435 beside the flange (w, h, depth), placed by workstation.hand_eye_T_flange_camera; [0, 0, 0]: none
    approach_yaws_deg: [0, 45, -45, 90, 135, 180]  # flange yaws tried per target, preferred first: the camera's side (-90 and -135 are beyond the Panda's joint 7)
    wall_clearance_m: 0.015      # m, target from the soil disk edge
    soil_support_radius_m: 0.01  # m, observed soil this close to a target
    single_view_uses_map: false  # one view: false = today's target stands, the map reports it
    # each container's latest map as <container>.bt (octovis): auto = $XDG_STATE_HOME/iwm/octomaps,
    # else /tmp/iwm-state-<uid>/octomaps; "" = not written
    maps_dir: auto
  service:
    max_pending_requests: 256
  state:
    # the command ledger (SQLite, WAL): every command id executed once, its answer kept for
    # repeats, also after a restart; auto = $XDG_STATE_HOME/iwm/soil_surface.db, else
    # /tmp/iwm-state-<uid>/soil_surface.db; :memory: = not persisted
    database: auto
    retention_days: 14.0
    max_entries: 20000
