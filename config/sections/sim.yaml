# iwm_sim: the simulated greenhouse world (simulation only). Defaults equal the schema
# (iwm_sim --help prints it).
sim:
  seed: 1
  speedup: 600.0            # simulated seconds per wall second
  wall_period_s: 0.05       # world thread period (wall)
  clock_rate_hz: 10.0       # SimClock rate
  truth_rate_hz: 1.0        # SimTruth republish rate (also on every change)
  start_time_h: 6.0         # hours since season day 0 00:00
  weather:
    eto_mm_per_day: 4.0     # mean daily ET0
    eto_variation: 0.15     # relative 1-sigma, day to day (seeded)
    sunrise_h: 6.0          # ET0 is a half-sine between sunrise and sunset
    sunset_h: 20.0
  crop:                     # FAO-56 Tables 11/12, sweet pepper
    kc_ini: 0.6
    kc_mid: 1.05
    kc_end: 0.9
    stage_days: [25.0, 35.0, 40.0, 20.0]
  soil:
    initial_depletion_raw: [0.2, 0.8]   # initial D_r uniform in [a, b] x RAW
    initial_freeboard_m: 0.02
    surface_jitter_m: 0.003
    settle_per_irrigation_m: 0.001
    settle_per_day_m: 0.0005
    max_settling_m: 0.02
    stiffness_model: probe_soil_models  # probe_soil_models (iwm/probe/soil_models.hpp) | table
    stiffness:                          # table: [dry at WP, wet at FC], N/m, log-linear
      coarse: [2000.0, 300.0]
      moderately_coarse: [5000.0, 500.0]
      medium: [10000.0, 800.0]
      fine: [30000.0, 1500.0]
  stones: {}                # container id -> stone depth below the surface, m
  stone_probability: 0.0
  stone_depth_range_m: [0.03, 0.08]
  max_substep_s: 300.0
