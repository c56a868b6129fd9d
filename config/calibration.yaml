# iwm calibration: the probe's curve and the assessment's models fitted on this
# greenhouse's visits against reference water contents (docs/calibration.md).
# iwm_scheduler calibrate --run build/graph-eval/calib-101/iwm.db,build/graph-eval/calib-101/references.csv --run build/graph-eval/calib-102/iwm.db,build/graph-eval/calib-102/references.csv
# 113 visits with a reference
probe:
  compensation:
    calibration_temperature_c: 22
  calibration:
    coarse: [[2072.4, 0.138], [2489.7, 0.1011], [2797.3, 0.08707], [2814.3, 0.09466], [2879.3, 0.07999], [2915.6, 0.07718], [2948, 0.07424], [3004.6, 0.07633], [3029.1, 0.07363], [3035.2, 0.07119], [3067.7, 0.06451], [3113.3, 0.0637], [3135.5, 0.06983], [3166.2, 0.06408], [3177, 0.06845], [3219.3, 0.06238], [3261.7, 0.05499], [3594.2, 0.04]]
    moderately_coarse: [[684.23, 0.2645], [1137, 0.1804], [1272.6, 0.1808], [1339.8, 0.1643], [1377.7, 0.158], [1412.8, 0.1752], [1453.8, 0.1606], [1492.3, 0.16], [1529.4, 0.1514], [1572.5, 0.1397], [1640.6, 0.1483], [1681.8, 0.1431], [1699.2, 0.143], [1714.4, 0.144], [1763.7, 0.1369], [1900.7, 0.1193], [1949, 0.1187], [2608.9, 0.088]]
    medium: [[392.77, 0.3105], [663.5, 0.2262], [798.66, 0.2127], [822, 0.2203], [845.89, 0.1951], [881.1, 0.207], [928.6, 0.1832], [1003.4, 0.1816], [1037.9, 0.1747], [1063.1, 0.1757], [1095.7, 0.1647], [1111, 0.1705], [1141.2, 0.1656], [1178.7, 0.1652], [1236.3, 0.1589], [1241.5, 0.1657], [1390.1, 0.1444], [2093.8, 0.104]]
    fine: [[163.6, 0.414], [348.26, 0.2978], [360.84, 0.2604], [366.74, 0.294], [369.54, 0.2873], [370.96, 0.2773], [390.02, 0.2819], [397.92, 0.2812], [413.21, 0.2658], [418.5, 0.2755], [427.84, 0.2566], [434.09, 0.25], [440.68, 0.2684], [444.94, 0.2672], [458.58, 0.2604], [476.3, 0.2296], [501.09, 0.2505], [927.29, 0.176]]
  assessment:
    texture:
      coarse: [8015.34, 1653.35, 56.637, 13.63, 0.165, 0.614]
      moderately_coarse: [11144.2, 1153.22, 51.46, 11.32, 0.148, 1.46]
      medium: [15170.9, 804.024, 48.308, 11.88, 0.177, 1.33]
      fine: [32925.4, 441.572, 41.422, 9.258, 0.147, 0.958]
    probe_sigma_vwc: 0.00368
    probe_sigma_rel: 0.039
scheduler:
  assessment:
    texture:
      coarse: [8015.34, 1653.35, 56.637, 13.63, 0.165, 0.614]
      moderately_coarse: [11144.2, 1153.22, 51.46, 11.32, 0.148, 1.46]
      medium: [15170.9, 804.024, 48.308, 11.88, 0.177, 1.33]
      fine: [32925.4, 441.572, 41.422, 9.258, 0.147, 0.958]
    probe_sigma_vwc: 0.00368
    probe_sigma_rel: 0.039
  # history: between-container sigmas of the feel and appearance residuals and the
  # probe's own persistent error (pp of available water), Texture order
    history:
      feel_container_sigma_pct: [8.53, 4.71, 5.81, 3.66]
      appearance_container_sigma_pct: [4.64, 15, 10.5, 12.2]
      anchor_sigma_pct: [5.85, 2.37, 1.41, 6.47]
