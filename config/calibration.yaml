# iwm calibration: the probe's curve and the assessment's models fitted on this
# greenhouse's visits against reference water contents (docs/calibration.md).
# iwm_scheduler calibrate --run build/graph-eval/calib-101/iwm.db,build/graph-eval/calib-101/references.csv --run build/graph-eval/calib-102/iwm.db,build/graph-eval/calib-102/references.csv --run build/graph-eval/calib-103/iwm.db,build/graph-eval/calib-103/references.csv --run build/graph-eval/calib-104/iwm.db,build/graph-eval/calib-104/references.csv
# 682 visits with a reference
probe:
  compensation:
    calibration_temperature_c: 22
  calibration:
    coarse: [[2041.2, 0.138], [2606.6, 0.0991], [3171.4, 0.06545], [3219.2, 0.05727], [3249.8, 0.057], [3272.3, 0.05679], [3287.4, 0.05582], [3298.1, 0.05517], [3313.9, 0.05498], [3324.1, 0.05538], [3330.4, 0.05326], [3338.2, 0.05394], [3352.8, 0.05192], [3364.6, 0.05372], [3375.5, 0.05137], [3389.3, 0.0531], [3417.8, 0.05353], [3589.8, 0.04]]
    moderately_coarse: [[668.43, 0.2645], [1214.8, 0.1828], [1577.5, 0.1515], [1676.2, 0.1486], [1711.8, 0.1322], [1740, 0.1366], [1760.3, 0.1304], [1782.2, 0.133], [1796.4, 0.132], [1815.7, 0.1299], [1826.7, 0.1315], [1840.8, 0.1296], [1860.9, 0.1295], [1881.4, 0.1326], [1905.6, 0.1297], [1926.8, 0.1278], [1998.8, 0.1225], [2647.8, 0.088]]
    medium: [[402.32, 0.3105], [634.6, 0.2455], [937.48, 0.1832], [1074.5, 0.1752], [1111.8, 0.168], [1148.7, 0.1614], [1174.5, 0.1616], [1180.7, 0.1577], [1196.3, 0.1645], [1210.1, 0.1603], [1229.7, 0.1572], [1242.9, 0.1584], [1257.3, 0.1564], [1273.3, 0.1545], [1304.3, 0.1553], [1330.6, 0.1483], [1375.9, 0.1471], [2048.1, 0.104]]
    fine: [[174.49, 0.414], [326.13, 0.3205], [400.72, 0.2794], [417.28, 0.2515], [427.26, 0.2602], [434.36, 0.2625], [440.74, 0.2544], [448.67, 0.2614], [453.52, 0.2592], [460.8, 0.2526], [467.84, 0.264], [471.64, 0.2592], [480.4, 0.2476], [486.52, 0.2451], [498.34, 0.2543], [509.27, 0.2437], [537.84, 0.2453], [921.09, 0.176]]
  assessment:
    texture:
      coarse: [7756.51, 1631.48, 57.653, 14.23, 0.15, 1.11]
      moderately_coarse: [10785.6, 1309.39, 51.531, 9.987, 0.149, 1.32]
      medium: [15009.7, 940.929, 48.418, 10.93, 0.167, 1.24]
      fine: [30540.2, 806.565, 40.676, 6.118, 0.174, 1.05]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0565
scheduler:
  assessment:
    texture:
      coarse: [7756.51, 1631.48, 57.653, 14.23, 0.15, 1.11]
      moderately_coarse: [10785.6, 1309.39, 51.531, 9.987, 0.149, 1.32]
      medium: [15009.7, 940.929, 48.418, 10.93, 0.167, 1.24]
      fine: [30540.2, 806.565, 40.676, 6.118, 0.174, 1.05]
    probe_sigma_vwc: 0.0001
    probe_sigma_rel: 0.0565
  # history: between-container sigmas of the feel and appearance residuals and the
  # probe's own persistent error (pp of available water), Texture order
    history:
      feel_container_sigma_pct: [8.01, 5.54, 5.15, 4.04]
      appearance_container_sigma_pct: [7.69, 12.8, 11.5, 17.2]
      anchor_sigma_pct: [4.24, 4.39, 3.98, 7.48]
