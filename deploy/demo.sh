#!/usr/bin/env bash
# The main job: installs what is missing, builds, starts the whole iwm graph on this machine
# in simulation (loopback-only DDS), runs container visits and ends with a report.
#
#   deploy/demo.sh [--days D] [--visits N] [--domain N] [--out DIR]
#
# Runs until simulated day D (default 2: about 5 minutes at the sim's 600x speed-up) or N
# visits, whichever comes first (N = 0: no limit).
# Output: DIR/report.md with DIR/report-water.png, the SQLite database DIR/iwm.db, service logs
# in DIR/logs.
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
"$here/launch.sh" --domain "$domain" --log-dir "$out/logs" -- \
  "$build/services/scheduler/iwm_scheduler" --domain "$domain" --config "$root/config/iwm.yaml" \
  --database "$out/iwm.db" --visits "$visits" --days "$days" --report "$out/report.md"
echo
echo "demo: report $out/report.md (plot $out/report-water.png), database $out/iwm.db, logs $out/logs/"
echo
cat "$out/report.md"
