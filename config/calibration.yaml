# iwm calibration: the probe's curve and the assessment's models fitted on this
# greenhouse's visits against reference water contents (docs/calibration.md).
# iwm_scheduler calibrate --run build/graph-eval/calib-101/iwm.db,build/graph-eval/calib-101/references.csv --run build/graph-eval/calib-102/iwm.db,build/graph-eval/calib-102/references.csv --run build/graph-eval/calib-103/iwm.db,build/graph-eval/calib-103/references.csv --run build/graph-eval/calib-104/iwm.db,build/graph-eval/calib-104/references.csv
# 544 visits with a reference
probe:
  compensation:
    calibration_temperature_c: 22
  calibration:
    coarse: [[2072.7, 0.138], [2568.7, 0.1016], [3030.1, 0.07332], [3164.8, 0.06016], [3211.3, 0.06078], [3253.3, 0.05515], [3273.3, 0.05543], [3283.2, 0.05528], [3303.6, 0.05438], [3311.9, 0.05187], [3321.1, 0.05269], [3328.6, 0.05332], [3335.3, 0.05302], [3352.1, 0.05448], [3364.6, 0.05305], [3372.7, 0.0531], [3389.1, 0.05344], [3569.8, 0.04]]
    moderately_coarse: [[621.16, 0.2645], [1101.6, 0.1875], [1490.5, 0.157], [1651.4, 0.1479], [1699.4, 0.1367], [1719.8, 0.1316], [1740.1, 0.1361], [1756.9, 0.1298], [1773.4, 0.1242], [1792.5, 0.1301], [1805.6, 0.1262], [1818, 0.129], [1835.3, 0.134], [1849.3, 0.1276], [1863.5, 0.1268], [1884.6, 0.1296], [1946.2, 0.1284], [2641.7, 0.088]]
    medium: [[472.99, 0.3105], [610.82, 0.2585], [801.74, 0.2285], [1071.2, 0.1694], [1105.6, 0.1661], [1142.8, 0.165], [1158.5, 0.1582], [1173.8, 0.1597], [1184.2, 0.1596], [1196.9, 0.1603], [1208.9, 0.1581], [1225.2, 0.1568], [1234.5, 0.1512], [1249.7, 0.1535], [1265.6, 0.1585], [1300.2, 0.1519], [1345.2, 0.1481], [1896.7, 0.104]]
    fine: [[174.82, 0.414], [317.25, 0.323], [388.72, 0.2725], [410.46, 0.2505], [419.54, 0.2632], [429.01, 0.2569], [435.33, 0.2467], [441.17, 0.2501], [448.96, 0.2483], [453.91, 0.2568], [459.33, 0.2559], [464.84, 0.251], [466.96, 0.2471], [473.54, 0.2485], [482.05, 0.2497], [492.23, 0.2538], [509.54, 0.2427], [858.16, 0.176]]
  assessment:
    texture:
      coarse: [7793.79, 1648.1, 57.665, 14.27, 0.155, 1.13]
      moderately_coarse: [10765.8, 1335.77, 51.573, 10.19, 0.144, 1.29]
      medium: [15121.5, 957.703, 48.28, 10.65, 0.153, 1.25]
      fine: [30242.1, 862.68, 40.74, 6.29, 0.172, 1.08]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0572
scheduler:
  assessment:
    texture:
      coarse: [7793.79, 1648.1, 57.665, 14.27, 0.155, 1.13]
      moderately_coarse: [10765.8, 1335.77, 51.573, 10.19, 0.144, 1.29]
      medium: [15121.5, 957.703, 48.28, 10.65, 0.153, 1.25]
      fine: [30242.1, 862.68, 40.74, 6.29, 0.172, 1.08]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0572
  # history: between-container sigmas of the feel and appearance residuals and the
  # probe's own persistent error (pp of available water), Texture order
    history:
      feel_container_sigma_pct: [8.27, 5.38, 4.92, 4.19]
      appearance_container_sigma_pct: [7.77, 12.7, 11.9, 16.9]
      anchor_sigma_pct: [4.1, 4.87, 4.4, 7.31]
