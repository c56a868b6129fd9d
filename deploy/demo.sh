#!/usr/bin/env bash
# The main job: installs what is missing, builds, starts the whole iwm graph on this machine
# in simulation (loopback-only DDS), runs container visits and ends with a report.
#
#   deploy/demo.sh [--days D] [--visits N] [--domain N] [--out DIR]
#
# Runs until simulated day D (default 2: about 5 minutes at the sim's 600x speed-up) or N
# visits, whichever comes first (N = 0: no limit).
# Output: DIR/report.md with DIR/report-water.png, DIR/html/report.html (the dashboard's pages
# of the run), the SQLite database DIR/iwm.db, service logs in DIR/logs. While it runs the
# dashboard serves http://127.0.0.1:8080/ ($IWM_DASHBOARD_PORT; another free port when taken).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
visits=0
days=2
domain=42
out="$root/report"
while [ $# -gt 0 ]; do
  case "$1" in
    --visits) visits="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo: unknown option '$1'" >&2; exit 2 ;;
  esac
done

"$here/build.sh"
build="${IWM_BUILD_DIR:-$root/build}"
mkdir -p "$out"
rm -f "$out/iwm.db" "$out/iwm.db-wal" "$out/iwm.db-shm" "$out/report.md" "$out/report-water.png"
rm -rf "$out/logs/state"  # a fresh database: the services start without an earlier run's state

echo
echo "demo: starting the graph (sim, ugv, camera, soil_surface, arm, probe) and the scheduler"
# iwm_graph_eval listens beside the graph as any outside DDS tool would: it records every
# published assessment and the simulated world's truth, so that the report can show how far the
# graph was from the truth (the scheduler never sees the truth).
eval_bin="$build/tests/bench/graph/iwm_graph_eval"
# The dashboard follows the run live (iwm_dashboard, docs/dashboard.md): its address and the
# operators' token are printed when it is up.
dash_bin="$build/services/dashboard/iwm_dashboard"
"$here/launch.sh" --domain "$domain" --log-dir "$out/logs" -- bash -c '
  if [ -x "$0" ]; then "$0" --domain "$1" --out "$2/truth" --label demo > "$2/logs/graph_eval.log" 2>&1 & ev=$!; sleep 2; fi
  "$3" --domain "$1" --config "$4" --database "$2/iwm.db" --visits "$5" --days "$6" &
  sc=$!
  if [ -x "$7" ]; then
    for _ in $(seq 1 100); do [ -s "$2/iwm.db" ] && break; sleep 0.1; done
    dash_log="$2/logs/dashboard.log"
    for listen in "127.0.0.1:${IWM_DASHBOARD_PORT:-8080}" 127.0.0.1:0; do
      "$7" --domain "$1" --config "$4" --database "$2/iwm.db" --sim-truth --listen "$listen" \
        --token-file "$2/dashboard.token" > "$dash_log" 2>&1 &
      da=$!
      url=""
      for _ in $(seq 1 50); do
        url="$(sed -n "s/^iwm_dashboard: serving \(http[^ ]*\) .*/\1/p" "$dash_log" | head -1)"
        [ -n "$url" ] && break
        kill -0 "$da" 2>/dev/null || break
        sleep 0.1
      done
      [ -n "$url" ] && break
      wait "$da" 2>/dev/null; da=""
    done
    if [ -n "$url" ]; then
      echo "demo: dashboard at $url (operator token $(cat "$2/dashboard.token"), in $2/dashboard.token)"
    else
      echo "demo: the dashboard did not start (see $dash_log); the run goes on without it"
    fi
  fi
  wait "$sc"
  rc=$?
  if [ -n "${da:-}" ]; then kill -TERM "$da"; wait "$da"; fi
  if [ -n "${ev:-}" ]; then kill -TERM "$ev"; wait "$ev"; fi
  exit $rc' "$eval_bin" "$domain" "$out" "$build/services/scheduler/iwm_scheduler" \
  "$root/config/iwm.yaml" "$visits" "$days" "$dash_bin"
truth=()
[ -f "$out/truth/truth.csv" ] && truth=(--truth "$out/truth/truth.csv")
"$build/services/scheduler/iwm_scheduler" --config "$root/config/iwm.yaml" --log-level warn \
  --database "$out/iwm.db" report --out "$out/report.md" "${truth[@]}" > /dev/null
if [ -f "$out/truth/summary.md" ]; then
  { echo; echo "## The graph against the simulated world's truth"; echo
    echo "Every SoilAssessment the graph published, paired with the world's available water at"
    echo "its time by an outside DDS subscriber (iwm_graph_eval; docs/graph-eval.md)."; echo
    sed '1,2d' "$out/truth/summary.md"; } >> "$out/report.md"
fi
# The same pages as the dashboard's, as a static HTML report of the record.
html=""
if [ -x "$dash_bin" ]; then
  rm -rf "$out/html"
  html="$("$dash_bin" --config "$root/config/iwm.yaml" --database "$out/iwm.db" export --out "$out/html")" || html=""
fi
echo
echo "demo: report $out/report.md (plot $out/report-water.png)${html:+, HTML report $html}, database $out/iwm.db, logs $out/logs/"
echo
cat "$out/report.md"
