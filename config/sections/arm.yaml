arm:
  control_rate_hz: 1000.0
  backend: sim
  tool_length_m: 0.25             # flange to probe tip: the probe on an extension, so that the flange stays above a grown canopy (docs/BENCHMARKS.md, multi-view)
  impedance:
    mass_kg: [5.0, 5.0, 5.0]
    damping_n_s_per_m: [2500.0, 2500.0, 2500.0]
    stiffness_n_per_m: [50000.0, 50000.0, 12500.0]
  adaptation:
    k: 1.0
    b: 0.02
    m: 0.0001
    gamma1: 1.0
    gamma1_star: 0.0
    p1: 10.0
    p2: 0.2
  filter:
    control_hz: 50.0
    guard_hz: 300.0
  sequence:
    safe_height_m: 0.10
    approach_velocity_m_s: 0.15
    descend_velocity_m_s: 0.045
    surface_uncertainty_m: 0.03
    contact_force_n: 0.4
    contact_force_ratio: 0.05
    settle_band: 0.05
    settle_window_s: 0.2
    descend_timeout_s: 30.0
    tare_s: 0.2
  safety:
    force_limit_n: 25.0
    max_set_force_n: 20.0
    min_set_force_n: 3.0
    max_depth_m: 0.15
    max_hold_s: 60.0
    max_velocity_m_s: 0.25
    max_acceleration_m_s2: 2.0
    stop_acceleration_m_s2: 60.0
    retract_velocity_m_s: 0.05
    guard_force_ratio: 1.15
    guard_stiffness_n_per_m: 100000.0
    guard_stop_time_s: 0.002
    guard_lead_s: 0.006
    impact_sigmas: 4.0
    rigid_ratio: 8.0
    rigid_min_stiffness_n_per_m: 10000.0
    force_noise_n: 0.1
    rigid_window_s: 0.008
    rigid_sigmas: 4.0
    rigid_min_travel_m: 0.000005
    watchdog_s: 0.02
    max_normal_tilt_rad: 0.6
    workspace_min_m: [-0.45, 0.15, -0.05]
    workspace_max_m: [0.45, 0.85, 0.80]
  sim:
    servo_bandwidth_hz: 20.0
    servo_damping: 1.0
    robot_stiffness_n_per_m: 100000.0
    force_noise_n: 0.1
    bias_max_n: 1.0
    bias_gradient_n_per_m: 1.0
    bias_velocity_n_s_per_m: 2.0
    soil_model: linear
    default_soil_stiffness_n_per_m: 2000.0
    seed: 1
    # simulated s of arm motion per wall s: 1 = real time; a simulation faster than real time
    # (tests/bench/graph/run_graph_eval.sh) sets its speed-up so that a visit takes the
    # simulated time it would take
    time_scale: 1.0
  # backend franka only (a Panda through libfranka >= 0.13, docs/arm.md "A real arm")
  franka:
    address: ""                  # the robot's FCI IP or hostname
    realtime: enforce            # enforce: refuse to run without a real-time kernel; ignore
    force_sign: 1                # makes O_F_ext_hat_K's z the force pushing the tip up: check once with a known push
    cartesian_stiffness: [3000, 3000, 3000, 300, 300, 300]  # N/m, Nm/rad: the robot's impedance
    collision_force_n: 60.0      # the robot's reflex, above safety.force_limit_n
    collision_torque_nm: 60.0
    joint_speed_rad_s: 0.4       # peak joint speed of the move home at start
    rotation_speed_rad_s: 0.5    # the flange turning to the probing yaw and back home
    max_velocity_m_s: 0.5        # franka::limitRate of the Cartesian command
    max_acceleration_m_s2: 4.0
    max_jerk_m_s3: 2000.0
    min_success_rate: 0.95       # control_command_success_rate below this is logged
  service:
    state_rate_hz: 200.0
    feedback_rate_hz: 50.0
    view_speed_m_s: 0.25         # camera speed between the views of a multi-view capture
    trace_rate_hz: 100.0
    realtime_priority: 40
    lock_memory: false
  state:
    # the command ledger (SQLite, WAL): every command id executed once, its answer kept for
    # repeats, also after a restart; auto = $XDG_STATE_HOME/iwm/arm.db, else
    # /tmp/iwm-state-<uid>/arm.db; :memory: = not persisted
    database: auto
    retention_days: 14.0
    max_entries: 20000
