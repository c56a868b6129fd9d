# iwm_sim: the simulated greenhouse world (simulation only). Defaults equal the schema
# (iwm_sim --help prints it).
sim:
  seed: 1
  speedup: 600.0            # simulated seconds per wall second
  wall_period_s: 0.05       # world thread period (wall)
  clock_rate_hz: 10.0       # SimClock rate
  truth_rate_hz: 1.0        # SimTruth republish rate (also on every change)
  start_time_h: 6.0         # hours since season day 0 00:00
  climate:                  # the greenhouse's own climate (docs/world.md, "Climate")
    enabled: true           # false: ET0 from weather.* below
    latitude_deg: 36.8      # Almeria, Spain
    longitude_deg: -2.4
    utc_offset_h: 0.0       # the sim clock is this standard time
    altitude_m: 20.0
    start_day_of_year: 152  # season day 0 = 1 June
    transmissivity: 0.62    # of the cover to global radiation
    cloud_mean: 0.25
    cloud_sigma: 0.22
    t_mean_c: 22.0          # inside, day 0
    t_trend_c_per_day: 0.04
    t_day_sigma_c: 1.5
    t_amplitude_c: 6.0      # half the daily range on a clear day
    heating_setpoint_c: 15.0
    vent_setpoint_c: 28.0
    rh_mean_pct: 68.0
    rh_day_sigma_pct: 6.0
    air_speed_m_s: 0.3      # vents closed
    air_speed_vent_m_s: 0.5 # added with the vents open
    station_period_s: 600.0 # the climate station's sample period (simulated)
    station_t_sigma_c: 0.2
    station_rh_sigma_pct: 2.0
    station_rs_sigma_rel: 0.03
    station_air_sigma_m_s: 0.05
    forecast_period_h: 3.0  # a 48 h forecast every 3 simulated hours
    forecast_hours: 48
    forecast_t_sigma_c: 0.5
    forecast_t_growth_c_per_h: 0.03
    forecast_cloud_sigma: 0.08
    forecast_cloud_growth_per_h: 0.004
    forecast_rh_sigma_pct: 3.0
    forecast_rh_growth_pct_per_h: 0.08
  drain_gauge:              # the workstation's tray and load cell under the irrigated pot
    enabled: true
    sigma_l: 0.003          # 1-sigma of a reading
    detect_l: 0.005         # below: reported as 0
    window_s: 600.0         # collects this long after an irrigation
  weather:                  # used with climate.enabled: false
    eto_mm_per_day: 4.0     # mean daily ET0
    eto_variation: 0.15     # relative 1-sigma, day to day (seeded)
    sunrise_h: 6.0          # ET0 is a half-sine between sunrise and sunset
    sunset_h: 20.0
  crop:                     # FAO-56 Tables 11/12, sweet pepper (kc_*, stage_days: plant.enabled false)
    et_factor_sigma: 0.08   # each plant's own share of Kc ETo (lognormal sigma)
    kc_ini: 0.6
    kc_mid: 1.05
    kc_end: 0.9
    stage_days: [25.0, 35.0, 40.0, 20.0]
  plant:                    # plants grow; their leaf area drives the ET (world.hpp)
    enabled: true
    leaf_area_max_m2: 0.05  # one-sided, a grown plant of vigour 1
    half_growth_age_days: 35.0
    growth_days: 8.0        # logistic time constant
    vigour_sigma: 0.25      # each plant's leaf area against the curve (lognormal sigma)
    height_max_m: 0.26
    kc_full: 1.10           # Kc = kc_full (1 - exp(-k LAI)) + kc_soil exp(-k LAI)
    kc_soil: 0.35
    extinction: 0.7
  soil:
    initial_depletion_raw: [0.2, 0.8]   # initial D_r uniform in [a, b] x RAW
    initial_freeboard_m: 0.02
    surface_jitter_m: 0.003
    settle_per_irrigation_m: 0.001
    settle_per_day_m: 0.0005
    max_settling_m: 0.02
  physics:                  # the world's own soil physics (docs/world.md)
    colour_scale: 1.0       # x every dry reflectance (robustness runs: 0.8, 1.2)
    stiffness_scale: 1.0    # x every stiffness (robustness runs: 0.5, 2)
    probe_exponent_scale: 1.0  # x the Archie exponent (robustness runs: 0.85, 1.15)
    light_gain: 0.9         # workstation illuminance (robustness runs: 0.63, 1.17)
    light_visit_sigma: 0.03
    organic_matter_sigma_pct: 0.6
    bulk_density_sigma: 0.04
    stiffness_container_sigma: 0.08
    stiffness_visit_sigma: 0.08
    salinity_sigma: 0.08
    pore_water_ec_ds_per_m: 1.2
    soil_temperature_c: 22.0
    soil_temperature_sigma_c: 1.0
    soil_temperature_swing_c: 2.5
  stones: {}                # container id -> stone depth below the surface, m
  stone_probability: 0.0
  stone_depth_range_m: [0.03, 0.08]
  max_substep_s: 300.0
