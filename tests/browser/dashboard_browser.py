#!/usr/bin/python3
"""The dashboard in a real browser (headless Chromium driven by Selenium).

  dashboard_browser.py record URL DATABASE SHOTS_DIR
      the dashboard serves a finished season's record (no scheduler running): the overview
      shows every container with the database's values, a container page draws its chart,
      the water page adds up to the record's applied litres.
  dashboard_browser.py live URL DATABASE SCHEDULER_LOG TOKEN_FILE SHOTS_DIR
      the dashboard follows the running graph: a published assessment reaches the open page
      within 1 s, an action without the token is refused and nothing reaches the scheduler,
      with the token the scheduler executes and records it.

Exits non-zero with the reason on the first failed check.
"""
import datetime
import json
import os
import re
import sqlite3
import sys
import time
import urllib.error
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By


def fail(why):
    print("FAIL: " + why, flush=True)
    sys.exit(1)


def check(cond, why):
    if not cond:
        fail(why)
    print("ok: " + why, flush=True)


def browser():
    o = Options()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1000", "--user-data-dir=" + os.environ.get("IWM_BROWSER_PROFILE", "/tmp/iwm-chromium")):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def wait_for(d, script, timeout_s, why):
    end = time.time() + timeout_s
    while time.time() < end:
        v = d.execute_script(script)
        if v:
            return v
        time.sleep(0.05)
    fail(why + " (waited %.0f s)" % timeout_s)


def open_route(d, url, route, name):
    d.get(url + route)
    wait_for(d, "return document.body.dataset.rendered === '%s'" % name, 20, name + " page rendered")
    return d.execute_script("return window.iwmRenderMs")


def js_errors(d, expected=()):
    """SEVERE console entries, but for the refusals the test provoked (`expected`: text in them)."""
    return [l for l in d.get_log("browser") if l["level"] == "SEVERE"
            and not any(x in l["message"] for x in expected)]


def db(path):
    c = sqlite3.connect("file:%s?mode=ro" % path, uri=True)
    c.row_factory = sqlite3.Row
    return c


def capacities(con):
    row = con.execute("SELECT value FROM meta WHERE key='greenhouse'").fetchone()
    return {c["id"]: c for c in json.loads(row[0])["containers"]}


def canvas_drawn(d, canvas_id):
    # Non-blank: some pixel of the chart's canvas is not transparent.
    return d.execute_script("""
        const c = document.getElementById(arguments[0]);
        if (!c || !c.width || !c.height) return 0;
        const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 3; i < px.length; i += 4) if (px[i] !== 0) n++;
        return n;""", canvas_id)


def record(url, database, shots):
    con = db(database)
    cap = capacities(con)
    rows = con.execute("SELECT id, depletion_mm, visits FROM containers ORDER BY id").fetchall()
    d = browser()
    try:
        ms = open_route(d, url, "#/", "overview")
        tiles = d.find_elements(By.CSS_SELECTOR, "#tiles .tile")
        check(len(tiles) == len(rows), "the overview shows every container of the record (%d tiles, %d rows)" % (len(tiles), len(rows)))
        for r in rows:
            t = d.find_element(By.ID, "tile-" + r["id"])
            want = 100.0 * (1.0 - r["depletion_mm"] / cap[r["id"]]["taw_mm"])
            got = float(t.get_attribute("data-aw"))
            if abs(got - want) > 0.051:
                fail("tile %s shows %.1f %% available water, the record %.2f %%" % (r["id"], got, want))
            if ("%.1f %%" % want) not in t.text:
                fail("tile %s text %r lacks %.1f %%" % (r["id"], t.text, want))
        check(True, "each tile shows the record's available water (to 0.05 pp) (rendered in %.0f ms)" % ms)
        d.save_screenshot(os.path.join(shots, "dashboard-overview.png"))

        first = rows[0]["id"]
        ms = open_route(d, url, "#/container/" + first, "container")
        n = canvas_drawn(d, "water-chart")
        check(n > 1000, "the container page draws its chart (%d painted pixels, rendered in %.0f ms)" % (n, ms))
        visits = d.find_elements(By.CSS_SELECTOR, "#visits > tr, #visits > tbody > tr")
        check(len(visits) - 1 == min(50, rows[0]["visits"]), "the container page lists its %d visits" % rows[0]["visits"])
        d.save_screenshot(os.path.join(shots, "dashboard-container.png"))

        open_route(d, url, "#/water", "water")
        applied = con.execute("SELECT SUM(volume_l) FROM irrigations WHERE status='applied'").fetchone()[0]
        head = d.find_element(By.TAG_NAME, "h2").text
        check(("%.2f l" % applied) in head, "the water page says the record's %.2f l (%r)" % (applied, head))
        check(canvas_drawn(d, "water-day-chart") > 1000, "the water page draws its chart")
        d.save_screenshot(os.path.join(shots, "dashboard-water.png"))
        errors = js_errors(d)
        check(not errors, "no errors in the browser's console %s" % errors)
    finally:
        d.quit()


def log_time(log, pattern):
    # spdlog's local time, ms: '2026-12-23T14:49:21.160 info  [scheduler] assessment visit=...'
    for line in open(log, errors="replace"):
        if re.search(pattern, line):
            stamp = line.split(" ", 1)[0]
            return datetime.datetime.strptime(stamp, "%Y-%m-%dT%H:%M:%S.%f").timestamp()
    return None


def post(url, path, token=None, body=b""):
    req = urllib.request.Request(url + path.lstrip("/"), data=body, method="POST")
    req.add_header("Content-Type", "application/json")
    if token:
        req.add_header("Authorization", "Bearer " + token)
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


def live(url, database, scheduler_log, token_file, shots):
    token = open(token_file).read().strip()
    d = browser()
    try:
        open_route(d, url, "#/", "overview")
        wait_for(d, "return document.querySelectorAll('#tiles .tile').length >= 4", 30,
                 "the overview shows the greenhouse's 4 containers")
        wait_for(d, "return document.getElementById('live').textContent === 'live'", 10, "the live stream is open")
        key = wait_for(d, "return document.body.dataset.lastAssessment", 240, "a published assessment reached the page")
        seen_ms = d.execute_script("return window.iwmSeen[arguments[0]]", key)
        container, visit = key.split("@", 1)
        time.sleep(0.5)  # the log line is flushed after the write
        published = log_time(scheduler_log, r"\bassessment visit=%s\b" % re.escape(visit))
        if published is None:
            fail("the scheduler's log has no assessment of %s" % visit)
        delay = seen_ms / 1000.0 - published
        check(delay < 1.0, "the assessment of %s (%s) was on the page %.3f s after the scheduler published it" % (container, visit, delay))
        tile = d.find_element(By.ID, "tile-" + container)
        check("conf " in tile.text, "its tile shows the new assessment's confidence (%r)" % tile.text)
        d.save_screenshot(os.path.join(shots, "dashboard-live.png"))

        # An action without the token: refused, and the scheduler never hears of it.
        open_route(d, url, "#/container/" + container, "container")
        d.find_element(By.ID, "act-pause").click()
        wait_for(d, "return document.getElementById('message').textContent.startsWith('Refused')", 10,
                 "the page says the action without a token was refused")
        status, body = post(url, "/api/containers/%s/pause" % container)
        check(status == 401, "the API refuses it too (%d %s)" % (status, body))
        time.sleep(1.0)
        con = db(database)
        n = con.execute("SELECT COUNT(*) FROM operator_commands").fetchone()[0]
        check(n == 0, "nothing reached the scheduler (%d operator commands on record)" % n)
        check(log_time(scheduler_log, r"operator_command") is None, "the scheduler's log has no operator command")

        # With the token: the scheduler executes it and records it like its own decisions.
        d.find_element(By.ID, "token").send_keys(token)
        d.execute_script("document.getElementById('token').dispatchEvent(new Event('change'))")
        d.find_element(By.ID, "act-pause").click()
        msg = wait_for(d, "const t = document.getElementById('message').textContent; return t.includes('executed') ? t : ''", 10,
                       "the page says the scheduler executed the pause")
        check(container in msg, "the answer names the container (%r)" % msg)
        row = db(database).execute("SELECT action, container_id, status, source FROM operator_commands").fetchone()
        check(row is not None and row["action"] == "pause" and row["container_id"] == container and row["status"] == "executed",
              "the scheduler recorded it: %s" % (dict(row) if row else None))
        wait_for(d, "return document.getElementById('fact-hold').textContent === 'paused'", 10,
                 "the page shows the container paused (from the scheduler's status)")
        d.save_screenshot(os.path.join(shots, "dashboard-action.png"))
        status, body = post(url, "/api/containers/%s/irrigate" % container, token, b'{"ml": 150}')
        check(status == 202 and body["status"] == "accepted", "a script's irrigation with the token is accepted (%d %s)" % (status, body))
        status, body = post(url, "/api/containers/%s/resume" % container, token)
        check(status == 200 and body["status"] == "executed", "and the resume executed (%d %s)" % (status, body))
        rows = db(database).execute("SELECT action, status FROM operator_commands ORDER BY rowid").fetchall()
        check([r["action"] for r in rows] == ["pause", "irrigate", "resume"], "all three on record: %s" % [tuple(r) for r in rows])
        open_route(d, url, "#/health", "health")
        names = [e.text for e in d.find_elements(By.CSS_SELECTOR, "#health td:first-child")]
        check("iwm_scheduler" in names and "iwm_dashboard" in names, "the health page lists the services (%s)" % names)
        d.save_screenshot(os.path.join(shots, "dashboard-health.png"))
        errors = js_errors(d, expected=["/pause - Failed to load resource: the server responded with a status of 401"])
        check(not errors, "no errors in the browser's console %s" % errors)
    finally:
        d.quit()


if __name__ == "__main__":
    if len(sys.argv) >= 5 and sys.argv[1] == "record":
        record(sys.argv[2], sys.argv[3], sys.argv[4])
    elif len(sys.argv) >= 7 and sys.argv[1] == "live":
        live(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6])
    else:
        print(__doc__)
        sys.exit(2)
