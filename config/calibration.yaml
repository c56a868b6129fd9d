# iwm calibration: the probe's curve and the assessment's models fitted on this
# greenhouse's visits against reference water contents (docs/calibration.md).
# iwm_scheduler calibrate --run build/graph-eval/calib-101/iwm.db,build/graph-eval/calib-101/references.csv --run build/graph-eval/calib-102/iwm.db,build/graph-eval/calib-102/references.csv --run build/graph-eval/calib-103/iwm.db,build/graph-eval/calib-103/references.csv --run build/graph-eval/calib-104/iwm.db,build/graph-eval/calib-104/references.csv
# 551 visits with a reference
probe:
  compensation:
    calibration_temperature_c: 22
  calibration:
    coarse: [[2032.4, 0.138], [2574.3, 0.09944], [3077.3, 0.07007], [3192.1, 0.06212], [3248.2, 0.05762], [3263.7, 0.05584], [3277.9, 0.05588], [3285.5, 0.05508], [3298.4, 0.05549], [3308.4, 0.05548], [3315, 0.05388], [3322.5, 0.05464], [3328.7, 0.05324], [3338, 0.05598], [3346.9, 0.05513], [3359.6, 0.05503], [3377, 0.0543], [3591, 0.04]]
    moderately_coarse: [[647.2, 0.2645], [1113.8, 0.1881], [1536.4, 0.1607], [1668.5, 0.1455], [1709.7, 0.1345], [1732.8, 0.1325], [1750.9, 0.1351], [1765, 0.1317], [1776.1, 0.1324], [1783.8, 0.1311], [1793.7, 0.1333], [1808.5, 0.1295], [1831.5, 0.1299], [1847.2, 0.1304], [1862.5, 0.1311], [1882.9, 0.1319], [1927.4, 0.1279], [2654, 0.088]]
    medium: [[517.45, 0.3105], [664.94, 0.2585], [782.2, 0.2349], [1085.5, 0.1741], [1116.4, 0.1701], [1149.5, 0.1609], [1155.1, 0.1661], [1174.8, 0.1674], [1186.9, 0.165], [1192.2, 0.1569], [1197.6, 0.1609], [1206.5, 0.1582], [1218.3, 0.1602], [1230.7, 0.1582], [1248.1, 0.163], [1269.9, 0.1559], [1317.1, 0.1526], [1876.1, 0.104]]
    fine: [[177.04, 0.414], [318.25, 0.3231], [384.2, 0.2807], [423.71, 0.2611], [430.46, 0.2513], [440.48, 0.2594], [444.25, 0.2596], [449.93, 0.2549], [456.16, 0.2571], [459.35, 0.2578], [461.9, 0.2549], [466.43, 0.2639], [473.46, 0.2482], [477.06, 0.2525], [483.5, 0.2629], [496.28, 0.2512], [514.59, 0.2482], [913.89, 0.176]]
  assessment:
    texture:
      coarse: [7734.51, 1668.52, 57.681, 14.3, 0.148, 1.12]
      moderately_coarse: [10608.3, 1335.2, 51.488, 9.988, 0.149, 1.29]
      medium: [14879, 966.84, 48.354, 10.89, 0.157, 1.24]
      fine: [28652.5, 928.253, 40.763, 6.471, 0.171, 1.06]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0539
scheduler:
  assessment:
    texture:
      coarse: [7734.51, 1668.52, 57.681, 14.3, 0.148, 1.12]
      moderately_coarse: [10608.3, 1335.2, 51.488, 9.988, 0.149, 1.29]
      medium: [14879, 966.84, 48.354, 10.89, 0.157, 1.24]
      fine: [28652.5, 928.253, 40.763, 6.471, 0.171, 1.06]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0539
  # history: between-container sigmas of the feel and appearance residuals and the
  # probe's own persistent error (pp of available water), Texture order
    history:
      feel_container_sigma_pct: [8.12, 5.53, 5.14, 4.15]
      appearance_container_sigma_pct: [7.78, 12.9, 11.5, 16.7]
      anchor_sigma_pct: [4.16, 4.6, 3.98, 7.04]
