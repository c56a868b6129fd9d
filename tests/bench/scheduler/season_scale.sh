#!/usr/bin/env bash
# Issue 16 item 4: a season at scale on one core. Runs `simulate-season --containers 1000
# --days 30 --ugvs 4 --workstations 2` (planner, its default sensing) RUNS times pinned to one
# core, the oracle once beside it, and the cost of sharing perceived geometries on a season
# small enough to perceive each container in its own (100 pots, 10 days: --geometries 0
# against the default 4). Prints Markdown; medians of the wall times.
#   tests/bench/scheduler/season_scale.sh [--build DIR] [--runs N] [--core C] [--no-compare]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
build="$root/build"
runs=3
core=1
compare=1
usage() { sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --core) core="$2"; shift 2 ;;
    --no-compare) compare=0; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "season_scale.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
bin="$build/services/scheduler/iwm_scheduler"
[[ -x "$bin" ]] || { echo "season_scale.sh: no $bin (build first)" >&2; exit 2; }
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "season_scale.sh: --runs must be a positive integer" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
pin=(taskset -c "$core")
command -v taskset >/dev/null || pin=()

season() {  # season OUT ARGS... : one JSON line into OUT
  local out="$1"; shift
  "${pin[@]}" "$bin" --config "$root/config/iwm.yaml" simulate-season "$@" --json \
    2>"$out.err" >"$out" || { cat "$out.err" >&2; exit 1; }
}
row() {  # row LABEL JSON
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import json, sys
label, path = sys.argv[1], sys.argv[2]
d = json.load(open(path))
s = d.get("sensing", {})
t = d.get("truth", {}).get("fused", {})
print("| %s | %.1f | %d | %.1f | %.1f | %.1f | %d | %s | %s | %s |" % (
    label, d["wall_s"], d["visits"], d["water_l"], d["stress_days"], d["ugv_km"],
    len(d["at_risk"]), s.get("renders", "-"), s.get("geometries", "-"),
    "%.2f" % t["rmse_pct"] if t else "-"))
EOF
}
median() { /usr/bin/python3 -c 'import sys,statistics; print("%.1f" % statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }
wall() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_s"])' "$1"; }

big=(--containers 1000 --days 30 --ugvs 4 --workstations 2)
echo "simulate-season ${big[*]}, pinned to core $core, $(date -u +%FT%TZ), $(git -C "$root" rev-parse --short HEAD)"
echo
echo "| run | wall s | visits | water l | stress-days | UGV km | at_risk | renders | geometries | fused pp |"
echo "|---|---|---|---|---|---|---|---|---|---|"
walls=()
for ((i = 1; i <= runs; i++)); do
  season "$tmp/p$i.json" "${big[@]}"
  row "planner $i" "$tmp/p$i.json"
  walls+=("$(wall "$tmp/p$i.json")")
done
season "$tmp/o.json" "${big[@]}" --policy oracle
row "oracle" "$tmp/o.json"
echo
echo "planner median wall: $(median "${walls[@]}") s over $runs runs (target <= 30 s)"
if [[ $compare -eq 1 ]]; then
  echo
  echo "Sharing geometries, --containers 100 --days 10 --ugvs 4 --workstations 2:"
  echo
  echo "| sensing | wall s | visits | water l | stress-days | UGV km | at_risk | renders | geometries | fused pp |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  small=(--containers 100 --days 10 --ugvs 4 --workstations 2)
  season "$tmp/own.json" "${small[@]}" --geometries 0
  row "own (0)" "$tmp/own.json"
  season "$tmp/shared.json" "${small[@]}" --geometries 4
  row "shared (4)" "$tmp/shared.json"
fi
