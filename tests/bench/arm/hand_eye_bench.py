#!/usr/bin/env python3
"""Hand-eye calibration over seeds (issue 14): `iwm_arm calibrate-hand-eye --sim` per seed,
the p50/p95 of the rotation and translation errors against the simulated mounting for the
refined estimate and for each cv::calibrateHandEye method alone; then what the transform does
to the soil surface: a scene rendered from the camera's true pose (the arm at the observation
pose the config's nominal transform asks for), detected with the calibrated, the true and the
nominal (uncalibrated) transform, each against the scene's truth.

Usage: hand_eye_bench.py BUILD_DIR [--seeds 20] [--views 15] [--out FILE.json]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile


def mat(v):
    return [[float(v[4 * i + j]) for j in range(4)] for i in range(4)]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def inv(t):
    r = [[t[j][i] for j in range(3)] for i in range(3)]
    p = [-sum(r[i][k] * t[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [p[0]], r[1] + [p[1]], r[2] + [p[2]], [0.0, 0.0, 0.0, 1.0]]


def flat(t):
    return " ".join("%.12g" % t[i][j] for i in range(4) for j in range(4))


def p95(v):
    v = sorted(v)
    return v[min(len(v) - 1, int(round(0.95 * (len(v) - 1))))]


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--views", type=int, default=15)
    ap.add_argument("--out", default="")
    a = ap.parse_args()
    arm = os.path.join(a.build, "services/arm/iwm_arm")
    cam = os.path.join(a.build, "services/camera/iwm_camera")
    soil = os.path.join(a.build, "services/soil_surface/iwm_soil_surface")
    runs, surf = [], {"calibrated": [], "true": [], "nominal": []}
    tmp = tempfile.mkdtemp(prefix="iwm-hand-eye-bench-")
    for seed in range(1, a.seeds + 1):
        out = subprocess.run([arm, "calibrate-hand-eye", "--sim", "--views", str(a.views),
                              "--seed", str(seed), "--json"], capture_output=True, text=True)
        r = json.loads(out.stdout)
        runs.append(r)
        print("seed %2d: %s %s rot %.4f deg trans %.3f mm (%.2f s)" % (
            seed, r["status"], r["method"], r.get("rotation_error_deg", float("nan")),
            1e3 * r.get("translation_error_m", float("nan")), r["seconds"]), file=sys.stderr)
        if r["status"] != "ok":
            continue
        # The observation pose: the arm goes where the nominal transform puts the camera.
        pcd = os.path.join(tmp, "scene-%d.pcd" % seed)
        nominal_view = json.loads(subprocess.run(
            [cam, "render", "--out", pcd, "--seed", str(seed), "--json"],
            capture_output=True, text=True).stdout)
        T_cam_nominal = mat(nominal_view["camera_pose"].split())
        F_obs = mul(T_cam_nominal, inv(mat(r["nominal_transform"])))
        real = mul(F_obs, mat(r["truth_transform"]))
        view = json.loads(subprocess.run(
            [cam, "render", "--out", pcd, "--seed", str(seed), "--camera-pose", flat(real),
             "--json"], capture_output=True, text=True).stdout)
        truth = view["truth"]
        for name, X in (("calibrated", mat(r["transform"])), ("true", mat(r["truth_transform"])),
                        ("nominal", mat(r["nominal_transform"]))):
            d = subprocess.run([soil, "detect", "--cloud", pcd, "--camera-pose",
                                flat(mul(F_obs, X)), "--table-z", str(view["table_z"]),
                                "--pot-height", str(view["pot_height"]), "--json"],
                               capture_output=True, text=True)
            j = json.loads(d.stdout)
            if not j.get("improved", {}).get("valid", False):
                surf[name].append(None)
                continue
            surf[name].append({"center_mm": 1e3 * dist(j["center"], truth["soil_center"]),
                               "g_min_mm": 1e3 * dist(j["g_min"], truth["g_min"])})
    ok = [r for r in runs if r["status"] == "ok"]
    summary = {"seeds": a.seeds, "views": a.views, "ok": len(ok),
               "refined": {"rotation_deg_p50": statistics.median(r["rotation_error_deg"] for r in ok),
                           "rotation_deg_p95": p95([r["rotation_error_deg"] for r in ok]),
                           "translation_mm_p50": 1e3 * statistics.median(r["translation_error_m"] for r in ok),
                           "translation_mm_p95": 1e3 * p95([r["translation_error_m"] for r in ok]),
                           "rotation_sigma_deg_p50": statistics.median(r["rotation_sigma_deg"] for r in ok),
                           "translation_sigma_mm_p50": 1e3 * statistics.median(r["translation_sigma_m"] for r in ok),
                           "reprojection_rms_px_p50": statistics.median(r["reprojection_rms_px"] for r in ok),
                           "seconds_p50": statistics.median(r["seconds"] for r in ok)},
               "methods": {}, "soil_surface": {}, "chosen": {}}
    for r in ok:
        summary["chosen"][r["method"]] = summary["chosen"].get(r["method"], 0) + 1
    for m in ("TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"):
        rot = [x["rotation_error_deg"] for r in ok for x in r["methods"] if x["name"] == m]
        tr = [1e3 * x["translation_error_m"] for r in ok for x in r["methods"] if x["name"] == m]
        valid = sum(1 for r in ok for x in r["methods"] if x["name"] == m and x["valid"])
        summary["methods"][m] = {"rotation_deg_p95": p95(rot), "translation_mm_p95": p95(tr),
                                 "valid": valid}
    for name, v in surf.items():
        good = [x for x in v if x]
        summary["soil_surface"][name] = {
            "valid": len(good), "of": len(v),
            "center_mm_p50": statistics.median(x["center_mm"] for x in good) if good else None,
            "center_mm_p95": p95([x["center_mm"] for x in good]) if good else None,
            "g_min_mm_p50": statistics.median(x["g_min_mm"] for x in good) if good else None,
            "g_min_mm_p95": p95([x["g_min_mm"] for x in good]) if good else None}
    text = json.dumps(summary, indent=2)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
