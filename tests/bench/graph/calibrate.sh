#!/usr/bin/env bash
# The shipped calibration, reproducibly: runs the whole graph on calibration seeds (never used
# by an evaluation) and fits the probe curve and the assessment's models on what the graph
# measured against the world's water content at each visit (docs/calibration.md).
#
#   tests/bench/graph/calibrate.sh [--seeds "101 102"] [--days 8] [--containers 12] [--out FILE]
#
# The runs start from the built-in defaults (no calibration file), with the containers' RAW at
# 75 % of TAW, a wide initial depletion and irrigation only once RAW is reached, so that the
# visits see dry soil as well as wet.
# Output: FILE (default config/calibration.yaml) and build/graph-eval/calib-SEED/ per run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="${IWM_BUILD_DIR:-$root/build}"
seeds="101 102"
days=8
containers=12
out="$root/config/calibration.yaml"
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --containers) containers="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "calibrate: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$build/graph-eval"
pids=()
runs=()
i=0
for s in $seeds; do
  dir="$build/graph-eval/calib-$s"
  "$here/run_graph_eval.sh" --seed "$s" --containers "$containers" --days "$days" \
    --depletion-fraction 0.75 --set "sim.soil.initial_depletion_raw=[0.0, 1.2]" \
    --set scheduler.irrigate_above_raw_frac=1.0 \
    --calibration none --domain $(( 80 + i )) --out "$dir" --label "calibration seed $s" \
    > "$build/graph-eval/calib-$s.log" 2>&1 &
  pids+=($!)
  runs+=(--run "$dir/iwm.db,$dir/references.csv")
  i=$(( i + 1 ))
done
for p in "${pids[@]}"; do wait "$p"; done
first=$(echo $seeds | awk '{print $1}')
"$build/services/scheduler/iwm_scheduler" --config "$build/graph-eval/calib-$first/config.yaml" \
  --log-level warn calibrate "${runs[@]}" --out "$out"
# The provenance in the file's header: paths relative to the checkout.
sed -i "s|$root/||g" "$out"
