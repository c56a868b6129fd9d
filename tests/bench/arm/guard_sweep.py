#!/usr/bin/env python3
"""Stone guard and rigid-obstacle detector sweep over the `iwm_arm simulate` command line.

Usage: guard_sweep.py IWM_ARM [KEY=VALUE ...]
  KEY is a key of the arm section (e.g. safety.guard_stop_time_s=0.003); the values go into a
  temporary --config file. Prints, for F_r = 10 N and 5 N:
  - settle: settling time on 200 / 500 / 1,000 N/m soil (exact surface, seed 1);
  - grid:   worst peak force (max of measured and true) over 72 stone cases (soils
            200/1,000/5,000/20,000 N/m, stone 0.5-20 mm deep, surface error -2/0/+2 cm, seed 5),
            how many exceed 1.2 F_r and how many miss the 2 % steady-state error;
  - rock:   rigid_obstacle detections on 1,000 N/m soil over a stone half way to the set-force
            depth, seeds 1-8, surface errors -4/0/+4 mm;
  - false:  false rigid_obstacle results on soils 800-20,000 N/m x linear/depth/plastic,
            seeds 1-8.
"""
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def write_config(overrides):
    sections = {}
    for kv in overrides:
        key, value = kv.split("=", 1)
        sec, name = key.split(".", 1)
        sections.setdefault(sec, {})[name] = value
    text = "arm:\n" + "".join(
        "  %s:\n" % sec + "".join("    %s: %s\n" % (k, v) for k, v in d.items())
        for sec, d in sections.items())
    fd, path = tempfile.mkstemp(suffix=".yaml")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return path


def main():
    exe, overrides = sys.argv[1], sys.argv[2:]
    cfg = write_config(overrides)

    def run(args):
        out = subprocess.run([exe, "--config", cfg, "simulate"] + args + ["--json"],
                             capture_output=True, text=True, check=True)
        return json.loads(out.stdout)

    pool = ThreadPoolExecutor(2)
    peak = lambda d: max(d["true_peak_force_n"], d["peak_force_n"])
    print("overrides:", " ".join(overrides) or "(defaults)")
    for F in (10.0, 5.0):
        f = ["--force", str(F)]
        settle = [run(["--stiffness", str(k)] + f)["settling_time_s"] for k in (200, 500, 1000)]
        print("F_r=%g settle s at 200/500/1000 N/m: %s" % (F, " / ".join("%.2f" % s for s in settle)))
        cases = [(k, d, e) for k in (200, 1000, 5000, 20000)
                 for d in (0.0005, 0.001, 0.002, 0.004, 0.008, 0.02) for e in (-0.02, 0.0, 0.02)]
        grid = list(pool.map(lambda c: run(
            ["--stiffness", str(c[0]), "--stone-depth", str(c[1]), "--surface-error", str(c[2]),
             "--seed", "5", "--hold", "0.5"] + f), cases))
        print("F_r=%g grid: worst peak %.2f N, > 1.2 F_r: %d/72, ss error > 2 %%: %d/72" % (
            F, max(peak(d) for d in grid), sum(peak(d) > 1.2 * F for d in grid),
            sum(d["steady_state_error_n"] > 0.02 * F for d in grid)))
        rocks = list(pool.map(lambda c: run(
            ["--stiffness", "1000", "--stone-depth", str(0.5 * F / 1000), "--seed", str(c[0]),
             "--surface-error", str(c[1]), "--hold", "0.5"] + f),
            [(s, e) for s in range(1, 9) for e in (-0.004, 0.0, 0.004)]))
        print("F_r=%g rock: detected %d/24, worst peak %.2f N" % (
            F, sum(d["status"] == "rigid_obstacle" for d in rocks), max(peak(d) for d in rocks)))
        soils = list(pool.map(lambda c: run(
            ["--stiffness", str(c[0]), "--soil-model", c[1], "--seed", str(c[2]), "--hold", "1"]
            + f), [(k, m, s) for k in (800, 2000, 5000, 20000)
                   for m in ("linear", "depth", "plastic") for s in range(1, 9)]))
        print("F_r=%g normal soils: false rigid_obstacle %d/96, other non-ok %d/96" % (
            F, sum(d["status"] == "rigid_obstacle" for d in soils),
            sum(d["status"] not in ("ok", "rigid_obstacle") for d in soils)))
    os.unlink(cfg)


if __name__ == "__main__":
    main()
