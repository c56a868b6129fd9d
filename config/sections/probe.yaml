# Section of iwm_probe (the lead merges it into config/iwm.yaml). Defaults equal the schema's
# (iwm_probe --help prints it). Calibration points: [raw counts of the 12-bit / 3.3 V / 10 kOhm
# front end, VWC m3/m3] per NRCS texture group, from `iwm_probe calibrate`.
probe:
  # the probe curve and assessment models fitted on the greenhouse's own visits
  # (`iwm_scheduler calibrate`, docs/calibration.md); its values override this section's
  calibration_file: calibration.yaml
  backend: sim
  iio:
    raw_path: /sys/bus/iio/devices/iio:device0/in_voltage0_raw
    # the probe thermistor's IIO temperature channel (milli-degC), e.g.
    # /sys/bus/iio/devices/iio:device0/in_temp0_input; empty: the probe has none
    temperature_path: ""
  # a microcontroller streaming one checksummed line per conversion (docs/probe-serial.md)
  serial:
    device: /dev/ttyACM0
    baud: 115200
    sample_timeout_s: 0.5
    connect_timeout_s: 3.0
    max_line_bytes: 96
  adc:
    bits: 12
    reference_v: 3.3
    divider_ohm: 10000.0
  pads:
    # contact: the simulated arm is a force-controlled spring contact (5 N -> 0.1-5 mm), so its
    # depth only says "touched"; depth: a real arm pushing the pads in (fraction = depth/length).
    insertion_model: contact
    min_contact_depth_m: 0.0
    length_m: 0.025
    insertion_tolerance: 0.8
    uses_at_start: 0
    drift_suspect_after_uses: 400
  sampling:
    rate_hz: 50.0
    default_window_s: 1.0
    max_window_s: 10.0
    pace_realtime: true
  compensation:
    # the resistance is referred to calibration_temperature_c at 2 %/degC with the probe's own
    # thermistor when it has one (thermistor: true), else with the assumed temperature_c
    temperature_c: 22.0
    calibration_temperature_c: 25.0
    thermistor: true
  quality:
    rail_margin_counts: 8
    vwc_min: 0.0
    vwc_max: 0.6
  sim:
    noise_v: 0.002
    contact_sigma: 0.04
    drift_per_use: 0.0005
    soil_temperature_c: 22.0
    thermistor: true
    thermistor_sigma_c: 0.3
    seed: 1
  state:
    # the command ledger: executed request ids + readings (SQLite, WAL): auto =
    # $XDG_STATE_HOME/iwm/probe.db, else /tmp/iwm-state-<uid>/probe.db; :memory: = not persisted
    database: auto
    retention_days: 14.0
    max_entries: 20000
  calibration_model: power_law
  calibration:
    coarse: [[277.8, 0.5098], [446.4, 0.3935], [691.6, 0.3056], [1115.4, 0.2254], [1539.6, 0.1778], [1965.3, 0.1437], [2611.6, 0.1042], [2980.4, 0.0846], [3355.4, 0.0650], [3650.1, 0.0484], [3785.4, 0.0396], [3917.6, 0.0295]]
    moderately_coarse: [[237.4, 0.5193], [390.5, 0.3911], [631.8, 0.2929], [892.4, 0.2343], [1320.2, 0.1767], [1780.6, 0.1372], [2293.3, 0.1052], [2765.7, 0.0812], [3070.6, 0.0670], [3464.9, 0.0487], [3637.7, 0.0400], [3825.0, 0.0295]]
    medium: [[201.9, 0.5096], [326.5, 0.3824], [479.4, 0.3015], [729.8, 0.2289], [1017.2, 0.1809], [1340.0, 0.1457], [1854.1, 0.1083], [2236.0, 0.0878], [2826.3, 0.0622], [3147.4, 0.0498], [3377.9, 0.0409], [3660.4, 0.0296]]
    fine: [[167.4, 0.4745], [220.3, 0.3969], [325.7, 0.3062], [474.7, 0.2364], [704.2, 0.1777], [987.2, 0.1365], [1309.7, 0.1070], [1711.6, 0.0823], [2129.4, 0.0638], [2614.4, 0.0471], [2855.4, 0.0399], [3176.8, 0.0310]]
  assessment:
    # [stiffness at WP N/m, stiffness at FC N/m, L* dry, L* drop dry->FC, sigma ln k, sigma L*],
    # fitted by `iwm_assessment_bench --fit --seed 1 --fit-seeds 20` (docs/assessment.md)
    texture:
      coarse: [8030.0, 2004.0, 62.04, 20.11, 0.180, 1.55]
      moderately_coarse: [12318.0, 1532.0, 55.05, 17.83, 0.154, 1.60]
      medium: [20155.0, 1211.0, 47.93, 15.97, 0.160, 1.63]
      fine: [39983.0, 792.0, 42.12, 14.10, 0.164, 1.55]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0366
    drift_sigma_factor: 2.0
    robot_compliance_m_per_n: 1.0e-5
    min_soil_compliance_m_per_n: 2.0e-6
    reference_white_l: 95.0
    exposure_sigma_log: 0.152
    min_lightness: 8.0
    min_soil_pixels: 200
    outlier_sigma: 3.5
    min_sigma_pct: 1.0
