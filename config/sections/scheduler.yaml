# iwm_scheduler: the greenhouse brain (iwm_scheduler --help lists every key with its unit and
# bounds, including scheduler.assessment.*).
scheduler:
  clock: sim                       # sim: follow iwm_sim's clock; wall: real time
  sim_clock:                       # what of the SimClock topic is believed
    source: iwm_sim                # only this participant's samples
    max_speedup: 100000.0
    max_jump_s: 3600.0             # sim s ahead of what the speed-up explains; back: never
  database: iwm.db
  calibration_file: calibration.yaml  # assessment models from `iwm_scheduler calibrate`
  eto_mm_per_day: 4.0              # ETo without a climate station (or climate.enabled: false)
  climate:                         # ETo from iwm/greenhouse/climate and climate_forecast
    enabled: true                  # FAO-56 Penman-Monteith of the station's samples (docs/eto.md)
    latitude_deg: 36.8             # the greenhouse's site (the sim's climate is set alike)
    longitude_deg: -2.4
    utc_offset_h: 0.0
    altitude_m: 20.0
    start_day_of_year: 152         # day 0 of the scheduler's clock
    max_gap_s: 3600.0
    keep_days: 14.0
  process_noise_mm2_per_day: 3.0    # the prior: learned from the visits (process_noise.learn)
  process_noise:                   # docs/assessment.md: what the forecast really misses by
    learn: true
    min_visits: 30                 # pooled revisits before the learned value is used
    window: 500
    floor_mm2_per_day: 0.05
    ceiling_mm2_per_day: 30.0
    container_min_visits: 8        # then a pot's own, when larger than the greenhouse's
  crop_cover:                      # Kc from the canopy cover each multi-view visit measures
    enabled: true                  # (FAO-56 ch. 9, Allen & Pereira 2009; docs/multiview.md)
    kc_min: 0.3                    # no canopy: the wet substrate
    kc_full: 1.05                  # a full canopy (FAO-56 Table 12 Kc_mid, sweet pepper)
    ml: 1.5                        # K_d = min(1, ml fc, fc^(1/(1+h)))
    max_age_days: 10.0             # older than this: the calendar's Kc again
  et_scale:                        # each container's ET scale, learned (docs/assessment.md §3c)
    learn: true
    sigma: 0.1                     # prior 1-sigma about 1 (0.3 without a climate station)
    drift_per_day: 0.0004
    min_et_mm: 1.0
  initial_depletion_raw_frac: 0.5  # a new container is believed half way to RAW...
  initial_sigma_raw_frac: 0.8      # ...with this much doubt, so it is visited first
  irrigate_above_raw_frac: 0.3
  refill_k_sigma: -1.0             # refill 1 sigma past field capacity: the pot is surely full
  drainage:                        # the drain gauge (iwm/irrigation/drainage): did it fill?
    enabled: true
    threshold_l: 0.01              # drained above this: the pot overflowed
    sigma_floor_l: 0.005
    taw_sigma_frac: 0.05           # doubt of the TAW the volumes are converted with
    anchor_refill: true            # refill a container until one refill overflowed
    miss_step_pct: 5.0             # more water per refill in a row that should have overflowed
    learn_scatter: true            # each sensor's real visit-to-visit scatter, from the anchors
    learn_scatter_min_dof: 4
  filter:                          # water and each sensor's persistent bias, per container
    enabled: true
    bias_drift_pct2_per_day: 0.05
    gate_sigma: 4.0
    refill_sigma_scale: 1.25
    greenhouse_bias_sigma_pct: [25.0, 25.0, 25.0]  # probe, feel, appearance
    min_visit_sigma_pct: 1.5
    learn_scatter: true            # each modality's per-visit variance from the innovations
    scatter_window: 200            # visits (exponential weighting)
    scatter_min_visits: 10
  ugv_speed_m_s: 0.5
  fleet:
    ugvs: [ugv1]                 # the ugv.ugv_id of each UGV dispatched to (a list)
    ugv_timeout_s: 20.0          # a UGV silent this long (wall) is out of the plan
  planner:
    k_sigma: 2.0
    lead_h: 9.0
    max_sigma_mm: 6.0
    service_s: 900.0
    min_revisit_h: 6.0
  visit:
    force_n: 10.0
    max_depth_m: 0.06
    hold_s: 2.0
    probe_window_s: 1.0
    frames: 1
    views: 3                     # per capture: the observation pose + 2 views from other sides
    mission_timeout_s: 120.0
    capture_timeout_s: 20.0
    sample_timeout_s: 60.0
    probe_timeout_s: 20.0
    irrigation_timeout_s: 60.0
    capture_attempts: 3
    sample_attempts: 2
    mission_attempts: 2
