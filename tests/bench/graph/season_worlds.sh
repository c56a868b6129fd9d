#!/usr/bin/env bash
# The assessment against the world's truth on seasons of worlds the calibration never saw:
# `iwm_scheduler simulate-season`, whose visits sense through the workstation's own code
# (SensingChain: renderer + soil-surface pipeline, sampler on the simulated arm, probe reader),
# on the default world and on each perturbation of issue 12 (soil colour +-20 %, stiffness x0.5
# and x2, probe exponent +-15 %, light +-30 %, and world C: colour x1.2, stiffness x2, light
# -30 %), for each seed. Prints one Markdown table (docs/BENCHMARKS.md).
#
#   tests/bench/graph/season_worlds.sh [--seeds "2026 2027 2029"] [--containers 12] [--days 8]
#                                      [--set SEC.KEY=V ...] [--out DIR]
#
# --set changes a key of every run's config (as run_graph_eval.sh --set). Two runs at a time.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="${IWM_BUILD_DIR:-$root/build}"
seeds="2026 2027 2029"
containers=12
days=8
out="$build/graph-eval/season-worlds"
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --containers) containers="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "season_worlds: unknown option '$1'" >&2; exit 2 ;;
  esac
done
sched="$build/services/scheduler/iwm_scheduler"
[ -x "$sched" ] || { echo "season_worlds: build first (deploy/build.sh): no $sched" >&2; exit 2; }
worlds=(
  "default|"
  "colour x1.2|colour_scale=1.2"
  "colour x0.8|colour_scale=0.8"
  "stiffness x2|stiffness_scale=2"
  "stiffness x0.5|stiffness_scale=0.5"
  "probe exponent x1.15|probe_exponent_scale=1.15"
  "probe exponent x0.85|probe_exponent_scale=0.85"
  "light -30 %|light_gain=0.63"
  "light +30 %|light_gain=1.17"
  "world C|colour_scale=1.2 stiffness_scale=2 light_gain=0.63"
)
rm -rf "$out"
mkdir -p "$out"
i=0
for w in "${worlds[@]}"; do
  physics=()
  for kv in ${w#*|}; do physics+=(--physics "$kv"); done
  dir="$out/w$i"
  "$here/run_graph_eval.sh" --config-only --out "$dir" "${physics[@]}" "${sets[@]}" > /dev/null
  echo "${w%%|*}" > "$dir/name"
  n=0
  for s in $seeds; do
    "$sched" --config "$dir/config.yaml" --log-level warn simulate-season --containers "$containers" \
      --days "$days" --seed "$s" --json > "$dir/seed-$s.json" &
    n=$(( n + 1 ))
    if [ $(( n % 2 )) -eq 0 ]; then wait; fi
  done
  wait
  printf 'season_worlds: %s done\n' "${w%%|*}" >&2
  i=$(( i + 1 ))
done
python3 - "$out" "$seeds" <<'PY'
import json, os, sys
out, seeds = sys.argv[1], sys.argv[2].split()
print("| world | fused RMSE pp (per seed) | from visit 3 | probe | feel | appearance | band right | 2σ | wrong@0.7 | stress-days | water l |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for d in sorted(os.listdir(out), key=lambda x: int(x[1:])):
    name = open(os.path.join(out, d, "name")).read().strip()
    rs = [json.load(open(os.path.join(out, d, f"seed-{s}.json"))) for s in seeds]
    t = [r["truth"] for r in rs]
    f = lambda xs: " / ".join("%.1f" % x for x in xs)
    mean = lambda xs: sum(xs) / len(xs)
    mod = lambda k: f([x["modalities"][k]["rmse_pct"] for x in t])
    print(f"| {name} | {f([x['fused']['rmse_pct'] for x in t])} | "
          f"{f([x['fused_from_third_visit']['rmse_pct'] for x in t])} | {mod('probe')} | "
          f"{mod('feel')} | {mod('appearance')} | {100 * mean([x['band_right'] for x in t]):.0f} % | "
          f"{100 * mean([x['within_2sigma'] for x in t]):.0f} % | "
          f"{' / '.join(str(x['wrong_band_confident']) for x in t)} | "
          f"{max(r['stress_days'] for r in rs):.2f} | {mean([r['water_l'] for r in rs]):.1f} |")
PY
