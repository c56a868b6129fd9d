# Camera service (iwm_camera). Defaults equal the schema in services/camera/src/core/camera_config.cpp.
camera:
  backend: sim                 # sim | playback (recorded clouds from file.path) | ros2
  frame_id: camera_optical
  resolution: 640x480          # 640x480 | 848x480 (D435 depth intrinsics)
  depth_min_m: 0.17            # m, D435 minimum Z at 640x480
  depth_max_m: 3.0             # m
  stream_rate_hz: 0.0          # Hz, 0: capture only on CaptureRequest
  arm_state_timeout_s: 2.0     # s, wait for an ArmState before refusing a capture
  view_timeout_s: 15.0         # s, multi-view capture: wait for the arm at each view
  file:
    path: ""                   # playback backend: a .pcd/.ply or a directory of them
    loop: true
  ros2:                        # ros2 backend: a ROS 2 camera driver on the same DDS domain
    cloud_topic: rt/camera/camera/depth/color/points   # realsense-ros, aligned to colour
    info_topic: rt/camera/camera/color/camera_info
    wait_s: 1.0                # s, for the first cloud after a capture is asked
  noise:                       # D435 depth error model
    enabled: true
    subpixel: 0.08             # px, sigma_z = z^2 * subpixel / (f * baseline)
    baseline_m: 0.050          # m
    hole_probability: 0.003
    flying_pixel_probability: 0.5
    edge_threshold_m: 0.015    # m
    grazing_cos_min: 0.10
    rgb_sigma: 3.0             # 8-bit levels
  scene:                       # used when the container's SimTruth is not known
    seed: 1
    pot:
      height_m: 0.18
      top_diameter_m: 0.20
      bottom_diameter_m: 0.15
      wall_thickness_m: 0.003
      rim_width_m: 0.008
      rim_height_m: 0.015
    soil:
      surface_height_m: 0.14   # m above the pot bottom
      relief_m: 0.01           # m peak-to-peak bound
      wetness: 0.5             # 0 dry .. 1 field capacity
    plant:
      enabled: true
      stem_height_m: 0.22
      stem_radius_m: 0.005
      stem_offset_max_m: 0.015
      leaves: 8
      leaf_length_m: 0.07
      leaf_width_m: 0.04
    back_wall: true
    wall_distance_m: 0.45
    neighbour: false
    neighbour_offset_x_m: 0.24
    reference_patch:           # white label over the rim facing the robot (L* reference)
      enabled: true
      width_m: 0.04
      height_m: 0.015
  state:
    # the command ledger (SQLite, WAL): every command id executed once, its answer kept for
    # repeats, also after a restart; auto = $XDG_STATE_HOME/iwm/camera.db, else
    # /tmp/iwm-state-<uid>/camera.db; :memory: = not persisted
    database: auto
    retention_days: 14.0
    max_entries: 20000
