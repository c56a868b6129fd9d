#!/usr/bin/env bash
# The shipped calibration, reproducibly: runs the workstation's code on calibration seeds (never
# used by an evaluation) and fits the probe curve and the assessment's models on what it
# measured against the world's water content at each visit (docs/calibration.md).
#
#   tests/bench/graph/calibrate.sh [--graph] [--seeds "101 102 103 104"] [--days 20]
#                                  [--containers 24] [--out FILE]
#
# Default: each seed is a season of `iwm_scheduler simulate-season --config-greenhouse`, whose
# visits sense through the graph's own code in one process (renderer + soil-surface pipeline,
# sampler on the simulated arm, probe reader: SensingChain); --graph: the whole graph over DDS
# instead (run_graph_eval.sh; about 25 min per 12 containers x 8 days, default then 2 seeds,
# 12 containers, 8 days). The runs start from the built-in defaults (no calibration file) and
# let the soil dry down as a grower's calibration would: RAW at 75 % of TAW, a wide initial
# depletion, irrigation only once the believed depletion reaches RAW (no forecast pessimism,
# no lead, refills short of field capacity), so that the visits see dry soil as well as wet.
# Output: FILE (default config/calibration.yaml) and build/graph-eval/calib-SEED/ per run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="${IWM_BUILD_DIR:-$root/build}"
mode=season
seeds=""
days=""
containers=""
out="$root/config/calibration.yaml"
while [ $# -gt 0 ]; do
  case "$1" in
    --graph) mode=graph; shift ;;
    --seeds) seeds="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --containers) containers="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "calibrate: unknown option '$1'" >&2; exit 2 ;;
  esac
done
if [ "$mode" = graph ]; then
  : "${seeds:=101 102}" "${days:=8}" "${containers:=12}"
else
  : "${seeds:=101 102 103 104}" "${days:=20}" "${containers:=24}"
fi
mkdir -p "$build/graph-eval"
pids=()
runs=()
i=0
for s in $seeds; do
  dir="$build/graph-eval/calib-$s"
  common=(--seed "$s" --containers "$containers" --depletion-fraction 0.75
          --set "sim.soil.initial_depletion_raw=[0.0, 1.2]" --set scheduler.irrigate_above_raw_frac=1.0
          --set scheduler.planner.k_sigma=0.0 --set scheduler.planner.lead_h=0.0
          --set scheduler.filter.enabled=false --set scheduler.refill_k_sigma=0.5
          --calibration none --out "$dir" --label "calibration seed $s")
  if [ "$mode" = graph ]; then
    "$here/run_graph_eval.sh" "${common[@]}" --days "$days" --domain $(( 80 + i )) \
      > "$build/graph-eval/calib-$s.log" 2>&1 &
  else
    "$here/run_graph_eval.sh" "${common[@]}" --config-only > /dev/null
    "$build/services/scheduler/iwm_scheduler" --config "$dir/config.yaml" --log-level warn \
      simulate-season --config-greenhouse --days "$days" --seed "$s" \
      --save-database "$dir/iwm.db" --references "$dir/references.csv" --json \
      > "$build/graph-eval/calib-$s.log" 2>&1 &
  fi
  pids+=($!)
  runs+=(--run "$dir/iwm.db,$dir/references.csv")
  i=$(( i + 1 ))
done
for p in "${pids[@]}"; do wait "$p" || { echo "calibrate: a run failed (see $build/graph-eval/calib-*.log)" >&2; exit 1; }; done
first=$(echo $seeds | awk '{print $1}')
"$build/services/scheduler/iwm_scheduler" --config "$build/graph-eval/calib-$first/config.yaml" \
  --log-level warn calibrate "${runs[@]}" --out "$out"
# The provenance in the file's header: paths relative to the checkout.
sed -i "s|$root/||g" "$out"
