#!/usr/bin/python3
"""The dashboard's numbers in Chromium (docs/BENCHMARKS.md, issue 15):

  bench_dashboard.py BUILD_DIR [--runs N] [--keep DIR]

  - the overview of 1,000 containers (a simulated season's record: 1,000 containers, 2 days);
  - a container page with 180 days of history (a 4-container, 180-day season's record, its
    belief log filled to the node's 30-minute interval: 8,640 points per container);
  - the dashboard's resident memory after those pages and 200 API reads.

Render time is the page's own measure (window.iwmRenderMs: from the route's start to its DOM
and charts drawn, the documents fetched over HTTP) and the full load (from the navigation's
start to the same moment, window.iwmRenderedAt: the page, its scripts and Chart.js loaded and
parsed too), each the median of N loads. Prints a Markdown table.
"""
import argparse
import os
import re
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../browser"))
from dashboard_browser import browser  # noqa: E402


def season(sched, containers, days, seed, db):
    t0 = time.time()
    subprocess.run([sched, "simulate-season", "--containers", str(containers), "--days", str(days),
                    "--seed", str(seed), "--save-database", db, "--json"], check=True,
                   stdout=subprocess.DEVNULL)
    return time.time() - t0


def densify(db, step_s=1800.0):
    # The season logs the belief every 6 h; the node every 30 min: fill in between linearly.
    con = sqlite3.connect(db)
    rows = con.execute("SELECT container_id, time_s, depletion_mm, sigma_mm FROM water_log "
                       "ORDER BY container_id, time_s").fetchall()
    extra = []
    for a, b in zip(rows, rows[1:]):
        if a[0] != b[0]:
            continue
        t = a[1] + step_s
        while t < b[1] - 1e-6:
            f = (t - a[1]) / (b[1] - a[1])
            extra.append((a[0], t, a[2] + f * (b[2] - a[2]), a[3] + f * (b[3] - a[3])))
            t += step_s
    con.executemany("INSERT OR IGNORE INTO water_log VALUES (?,?,?,?)", extra)
    con.commit()
    n = con.execute("SELECT COUNT(*) FROM water_log WHERE container_id=(SELECT MIN(id) FROM containers)").fetchone()[0]
    con.close()
    return n


def serve(dash, db, workdir, name):
    log = open(os.path.join(workdir, name + ".log"), "w")
    p = subprocess.Popen([dash, "--domain", "217", "--database", db, "--listen", "127.0.0.1:0",
                          "--token-file", os.path.join(workdir, "token")], stdout=log, stderr=log)
    for _ in range(100):
        time.sleep(0.1)
        m = re.search(r"serving (http\S+)", open(os.path.join(workdir, name + ".log")).read())
        if m:
            return p, m.group(1)
    p.kill()
    sys.exit("the dashboard did not start: " + open(os.path.join(workdir, name + ".log")).read())


def rss_mb(pid):
    for line in open("/proc/%d/status" % pid):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def measure(d, url, route, name, runs):
    own, full = [], []
    for _ in range(runs):
        d.get("about:blank")
        d.get(url + route)
        end = time.time() + 30
        while time.time() < end and d.execute_script("return document.body.dataset.rendered") != name:
            time.sleep(0.01)
        own.append(d.execute_script("return window.iwmRenderMs"))
        full.append(d.execute_script("return window.iwmRenderedAt"))
    return statistics.median(own), statistics.median(full), min(own), max(own)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--keep")
    a = ap.parse_args()
    dash = os.path.join(a.build, "services/dashboard/iwm_dashboard")
    sched = os.path.join(a.build, "services/scheduler/iwm_scheduler")
    work = a.keep or tempfile.mkdtemp(prefix="iwm-dash-bench-")
    os.makedirs(work, exist_ok=True)
    os.environ["IWM_BROWSER_PROFILE"] = os.path.join(work, "chromium")
    big, long_ = os.path.join(work, "c1000.db"), os.path.join(work, "d180.db")
    for f in (big, long_):
        for s in ("", "-wal", "-shm"):
            if os.path.exists(f + s):
                os.remove(f + s)
    t_big = season(sched, 1000, 2, 11, big)
    t_long = season(sched, 4, 180, 12, long_)
    points = densify(long_)
    rows = []
    d = browser()
    try:
        p, url = serve(dash, big, work, "c1000")
        own, full, lo, hi = measure(d, url, "#/", "overview", a.runs)
        tiles = d.execute_script("return document.querySelectorAll('#tiles .tile').length")
        rows.append(("overview, %d containers" % tiles, own, full, lo, hi, "≤ 500 ms"))
        for _ in range(200):
            urllib.request.urlopen(url + "api/overview").read()
        rss_big = rss_mb(p.pid)
        p.terminate()
        p.wait()
        p, url = serve(dash, long_, work, "d180")
        cid = sqlite3.connect(long_).execute("SELECT MIN(id) FROM containers").fetchone()[0]
        own, full, lo, hi = measure(d, url, "#/container/" + cid, "container", a.runs)
        rows.append(("container page, 180 days (%d belief points, thinned to 1,500)" % points, own, full, lo, hi, "≤ 300 ms"))
        for _ in range(200):
            urllib.request.urlopen(url + "api/containers/" + cid).read()
        rss_long = rss_mb(p.pid)
        p.terminate()
        p.wait()
    finally:
        d.quit()
    print("records: 1,000 containers x 2 days in %.1f s, 4 containers x 180 days in %.1f s" % (t_big, t_long))
    print()
    print("| page | rendered (median of %d), ms | full load (median), ms | min-max, ms | target |" % a.runs)
    print("|---|---:|---:|---:|---|")
    for r in rows:
        print("| %s | %.0f | %.0f | %.0f-%.0f | %s |" % r)
    print()
    print("| dashboard resident memory after the pages and 200 API reads | MB | target |")
    print("|---|---:|---|")
    print("| 1,000-container record | %.0f | ≤ 100 MB |" % rss_big)
    print("| 180-day record | %.0f | ≤ 100 MB |" % rss_long)
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
