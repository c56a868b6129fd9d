#!/usr/bin/env bash
# The dashboard in headless Chromium (ctest label browser): first on a finished season's
# record, then on the running graph with a real scheduler (DDS domain $1, loopback only).
#
#   tests/browser/dashboard_browser_test.sh DOMAIN BUILD_DIR [SHOTS_DIR]
#
# Keeps its directory (logs, databases, screenshots) when it fails.
set -uo pipefail
domain="$1"
build="$2"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
dir="$(mktemp -d /tmp/iwm-browser.XXXXXX)"
shots="${3:-$dir/shots}"
mkdir -p "$shots"
export IWM_BROWSER_PROFILE="$dir/chromium"
dash="$build/services/dashboard/iwm_dashboard"
sched="$build/services/scheduler/iwm_scheduler"
py=/usr/bin/python3  # Debian's, with python3-selenium (not a pyenv shim's)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
}
trap cleanup EXIT

for tool in /usr/bin/chromium /usr/bin/chromedriver; do
  # 77: skipped (ctest SKIP_RETURN_CODE), as on a machine installed with IWM_WITH_BROWSER=0
  [ -x "$tool" ] || { echo "browser test: $tool missing (deploy/install-deps.sh installs it): skipped"; exit 77; }
done

# Waits for the dashboard's "serving URL" line in $1; prints the URL.
dashboard_url() {
  for _ in $(seq 1 100); do
    url="$(sed -n 's/^iwm_dashboard: serving \(http[^ ]*\) .*/\1/p' "$1" | head -1)"
    [ -n "$url" ] && { echo "$url"; return 0; }
    sleep 0.1
  done
  echo "browser test: the dashboard did not start; its log:" >&2
  cat "$1" >&2
  return 1
}

echo "== the record of a finished season (12 containers, 10 days)"
"$sched" simulate-season --containers 12 --days 10 --seed 5 --save-database "$dir/season.db" \
  --json > "$dir/season.json" || { echo "simulate-season failed"; exit 1; }
"$dash" --domain "$domain" --database "$dir/season.db" --listen 127.0.0.1:0 \
  --token-file "$dir/token" > "$dir/dashboard-record.log" 2>&1 &
pids+=($!)
url="$(dashboard_url "$dir/dashboard-record.log")" || exit 1
"$py" "$here/dashboard_browser.py" record "$url" "$dir/season.db" "$shots" || {
  echo "browser test failed; kept $dir"; trap - EXIT; cleanup; exit 1; }
cleanup
pids=()

echo "== the running graph"
export -f dashboard_url  # for the command launch.sh runs
"$root/deploy/launch.sh" --domain "$domain" --log-dir "$dir/logs" -- bash -c '
  dir="$1"; dash="$2"; sched="$3"; domain="$4"; py="$5"; here="$6"; shots="$7"
  "$sched" --domain "$domain" --config "$IWM_CONFIG" --database "$dir/live.db" --visits 0 \
    --days 30 > "$dir/scheduler.log" 2>&1 &
  s=$!
  for _ in $(seq 1 100); do [ -s "$dir/live.db" ] && break; sleep 0.1; done
  "$dash" --domain "$domain" --config "$IWM_CONFIG" --database "$dir/live.db" --sim-truth \
    --listen 127.0.0.1:0 --token-file "$dir/token" > "$dir/dashboard-live.log" 2>&1 &
  d=$!
  rc=1
  if url="$(dashboard_url "$dir/dashboard-live.log")"; then
    "$py" "$here/dashboard_browser.py" live "$url" "$dir/live.db" "$dir/scheduler.log" "$dir/token" "$shots"
    rc=$?
  fi
  kill -TERM "$d" "$s" 2>/dev/null; wait "$d" "$s" 2>/dev/null
  exit $rc' _ "$dir" "$dash" "$sched" "$domain" "$py" "$here" "$shots"
rc=$?
if [ $rc -ne 0 ]; then
  echo "browser test failed; kept $dir (scheduler.log, dashboard-*.log, logs/, shots/)"
  trap - EXIT
  exit $rc
fi
rm -rf "$dir"
echo "browser test: passed"
