#!/usr/bin/env bash
# Issue 6 evaluation: a 30-day season of 24 containers, the three policies on the same world
# (same seed) side by side, for several seeds. Prints a Markdown table; medians at the end.
#   tests/bench/scheduler/season_eval.sh [build-dir] [seeds...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
build="${1:-$root/build}"
shift || true
seeds=("${@:-1 2 3 4 5}")
bin="$build/services/scheduler/iwm_scheduler"
echo "| seed | policy | water l | stress days | drainage l | UGV km | visits | assessment RMSE pp |"
echo "|---|---|---|---|---|---|---|---|"
for seed in ${seeds[@]}; do
  for policy in planner timer oracle; do
    "$bin" --config "$root/config/iwm.yaml" simulate-season --containers 24 --days 30 \
      --seed "$seed" --eto 4 --policy "$policy" --json |
      sed -E 's/.*"assessment_rmse_pct":([0-9.e+-]+).*"drainage_l":([0-9.e+-]+).*"stress_days":([0-9.e+-]+).*"ugv_km":([0-9.e+-]+).*"visits":([0-9]+).*"water_l":([0-9.e+-]+).*/\1 \2 \3 \4 \5 \6/' |
      awk -v s="$seed" -v p="$policy" '{printf "| %s | %s | %.1f | %.3f | %.1f | %.2f | %d | %.1f |\n", s, p, $6, $3, $2, $4, $5, $1}'
  done
done
