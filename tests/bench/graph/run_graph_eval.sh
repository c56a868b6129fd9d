#!/usr/bin/env bash
# Runs the whole iwm graph in simulation over real DDS (loopback) on a greenhouse of N
# containers (the four textures in turn) and scores every SoilAssessment it publishes against
# the world's truth at that moment (iwm_graph_eval). docs/graph-eval.md explains the numbers.
#
#   tests/bench/graph/run_graph_eval.sh [options]
#
# Options:
#   --seed S            world seed (default 2026; calibration seeds are 101.., never evaluated)
#   --containers N      containers (default 12)
#   --days D            simulated days (default 5)
#   --speedup X         simulated seconds per wall second (default 600)
#   --device-time T     sim (default): the simulated UGV moves on the world's time
#                       (ugv.time_scale = the speed-up), the arm 10x faster than real time
#                       (arm.sim.time_scale 10: its 2 s hold, 0.2 wall s, still leaves the
#                       probe's DDS round trip time), the probe's window is not held in wall
#                       time: a visit takes about 20 simulated minutes at 600x; real: all
#                       move in wall time as in the demo (a visit then takes about 3.5
#                       simulated hours and the workstation is the bottleneck)
#   --depletion-fraction P  FAO-56 p of every container (default 0.5: RAW = half of TAW); the
#                       calibration runs use 0.75 so that visits also see drier soil
#   --domain N          DDS domain (default 61)
#   --out DIR           results (default build/graph-eval/seed-S)
#   --calibration FILE  calibration the probe and scheduler load (default config/calibration.yaml;
#                       "none": the built-in defaults)
#   --physics K=V       a sim.physics key (repeatable): colour_scale=1.2, stiffness_scale=0.5,
#                       probe_exponent_scale=1.15, light_gain=0.63 ...
#   --set SEC.KEY=V     any other scalar key of the shipped sections, e.g.
#                       scheduler.irrigate_above_raw_frac=1.0 (repeatable; the key must exist)
#   --label TEXT        written into the summary
#   --config-only       write DIR/config.yaml and stop (what simulate-season --config-greenhouse
#                       and calibrate.sh --season run on)
# Output in DIR: summary.md / summary.json / pairs.csv / references.csv / error-by-visit.png
# (iwm_graph_eval), iwm.db and report.md (the scheduler's), logs/, config.yaml (what ran).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="${IWM_BUILD_DIR:-$root/build}"
seed=2026
containers=12
days=5
speedup=600
device_time=sim
pfrac=0.5
domain=61
out=""
calibration="$root/config/calibration.yaml"
label=""
config_only=0
physics=()
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) seed="$2"; shift 2 ;;
    --containers) containers="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --speedup) speedup="$2"; shift 2 ;;
    --device-time) device_time="$2"; shift 2 ;;
    --depletion-fraction) pfrac="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --calibration) calibration="$2"; shift 2 ;;
    --physics) physics+=("$2"); shift 2 ;;
    --set) sets+=("$2"); shift 2 ;;
    --label) label="$2"; shift 2 ;;
    --config-only) config_only=1; shift ;;
    -h|--help) sed -n '2,34p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_graph_eval: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || out="$build/graph-eval/seed-$seed"
for exe in sim/iwm_sim scheduler/iwm_scheduler; do
  [ -x "$build/services/$exe" ] || { echo "run_graph_eval: build first (deploy/build.sh): no $build/services/$exe" >&2; exit 2; }
done
eval_bin="$build/tests/bench/graph/iwm_graph_eval"
[ "$config_only" = 1 ] || [ -x "$eval_bin" ] || { echo "run_graph_eval: no $eval_bin (IWM_BUILD_BENCH=ON)" >&2; exit 2; }
if [ "$calibration" != "none" ]; then
  [ -f "$calibration" ] || { echo "run_graph_eval: calibration '$calibration' not found" >&2; exit 2; }
  calibration="$(cd "$(dirname "$calibration")" && pwd)/$(basename "$calibration")"
fi
rm -rf "$out"
mkdir -p "$out"
cfg="$out/config.yaml"

# The greenhouse: N containers, textures in turn, slots in rows of 6.
textures=(coarse moderately_coarse medium fine)
{
  cat "$root/config/sections/workstation.yaml"
  echo "greenhouse:"
  echo "  layout:"
  echo "    workstation: [0.0, 0.0]"
  echo "    ugv_home: [0.0, -1.0]"
  echo "    slots:"
  for i in $(seq 1 "$containers"); do
    row=$(( (i - 1) / 6 )); col=$(( (i - 1) % 6 ))
    echo "      S$i: [$(( 2 + col )).0, $(( 2 + 2 * row )).0]"
  done
  echo "  containers:"
  for i in $(seq 1 "$containers"); do
    t=${textures[$(( (i - 1) % 4 ))]}
    printf '    - {id: c%02d, slot: S%d, texture: %s, planted_day: -%d, depletion_fraction: %s}\n' \
      "$i" "$i" "$t" $(( 20 + (i * 7) % 30 )) "$pfrac"
  done
  for f in sim ugv camera soil_surface arm probe scheduler; do
    echo
    cat "$root/config/sections/$f.yaml"
  done
} > "$cfg"

# Sets the value of one dotted key in $cfg (the key must be there), keeping its comment.
setkey() {
  local dotted="$1" value="$2"
  awk -v key="$dotted" -v val="$value" '
    BEGIN { n = split(key, k, "."); depth = 0; done = 0 }
    {
      line = $0
      match(line, /^ */); ind = RLENGTH / 2
      if (line ~ /^ *#/ || line ~ /^ *$/) { print; next }
      name = line; sub(/^ */, "", name); sub(/:.*/, "", name)
      # the path of the current line: keep the names of the enclosing levels
      path[ind] = name
      for (i = ind + 1; i <= 10; i++) delete path[i]
      match_ok = (ind == n - 1)
      for (i = 0; i < n && match_ok; i++) if (path[i] != k[i + 1]) match_ok = 0
      if (match_ok && !done) {
        indent = sprintf("%" (2 * ind) "s", "")
        comment = ""
        if (index(line, " #") > 0) comment = "  " substr(line, index(line, " #") + 1)
        print indent name ": " val comment
        done = 1
        next
      }
      print
    }
    END { if (!done) exit 3 }' "$cfg" > "$cfg.new" || { echo "run_graph_eval: no key $dotted in the config" >&2; rm -f "$cfg.new"; exit 2; }
  mv "$cfg.new" "$cfg"
}
setkey sim.seed "$seed"
setkey sim.speedup "$speedup"
case "$device_time" in
  sim)
    setkey ugv.time_scale "$speedup"
    setkey arm.sim.time_scale "$(awk -v s="$speedup" 'BEGIN { print (s > 10 ? 10 : (s < 1 ? 1 : s)) }')"
    setkey probe.sampling.pace_realtime false ;;
  real) ;;
  *) echo "run_graph_eval: --device-time must be sim or real, not '$device_time'" >&2; exit 2 ;;
esac
for kv in "${physics[@]}"; do setkey "sim.physics.${kv%%=*}" "${kv#*=}"; done
for kv in "${sets[@]}"; do setkey "${kv%%=*}" "${kv#*=}"; done
if [ "$calibration" = "none" ]; then
  setkey probe.calibration_file '""'
  setkey scheduler.calibration_file '""'
else
  setkey probe.calibration_file "$calibration"
  setkey scheduler.calibration_file "$calibration"
fi
if [ "$config_only" = 1 ]; then
  echo "$cfg"
  exit 0
fi

echo "graph-eval: seed $seed, $containers containers, $days days at ${speedup}x (devices on $device_time time), domain $domain -> $out"
[ ${#physics[@]} -eq 0 ] || echo "graph-eval: world physics ${physics[*]}"
[ -n "$label" ] || label="seed $seed, $containers containers, $days days${physics:+, ${physics[*]}}"
start=$(date +%s)
"$root/deploy/launch.sh" --domain "$domain" --config "$cfg" --log-dir "$out/logs" -- bash -c '
  "$0" --domain "$1" --out "$2" --label "$3" > "$2/logs/graph_eval.log" 2>&1 &
  ev=$!
  sleep 2
  "$4" --domain "$1" --config "$5" --database "$2/iwm.db" --days "$6" --report "$2/report.md"
  rc=$?
  kill -TERM $ev; wait $ev
  exit $rc' "$eval_bin" "$domain" "$out" "$label" "$build/services/scheduler/iwm_scheduler" "$cfg" "$days"
echo "graph-eval: done in $(( $(date +%s) - start )) s"
cat "$out/summary.md"
