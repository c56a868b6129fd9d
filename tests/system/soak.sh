#!/usr/bin/env bash
# Soak test: the graph on two network-namespace hosts (workstation: sim, camera, soil_surface,
# arm, probe; UGV: ugv, scheduler) for --days simulated days, with 10 % of the link's packets
# dropped both ways, a random service SIGKILLed and started again every --kill-every wall
# seconds, and an outside participant (tests/system/replayer.cpp) replaying every command and
# event it saw, plus forged sim clocks a day back and 30 days ahead, every 20 s.
#
#   tests/system/soak.sh --domain N --build-dir DIR [--days 14] [--speedup 4000]
#                        [--kill-every 40] [--seed S]
#
# CI runs the short form (ctest soak.short: 14 days at 4,000x, about 6 minutes); the long form is
# the shipped speed-up: --speedup 600 (14 days in 34 minutes; docs/testing.md).
# The sim is never killed: it is the world (its state is the truth the checks compare with),
# and so is the discovery server (the network). Passes when, at the end:
#  - the scheduler ran to the last day and exited 0;
#  - every irrigation decided was applied exactly once: the world's log equals the scheduler's
#    database, and no UGV instance applied a command id twice;
#  - no visit is left open, every container is back in its slot, every belief is finite;
#  - the scheduler's time never went back and no forged clock moved it (visits in order, none
#    after the last day), and the forged clocks were refused;
#  - no service's resident memory grew over its life (after a 60 s warm-up) by more than
#    25 % + 30 MB.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=netns.sh
. "$here/netns.sh"

domain=205
build_dir="${IWM_BUILD_DIR:-$root/build}"
days=14
speedup=4000
kill_every=40
seed=$$
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --speedup) speedup="$2"; shift 2 ;;
    --kill-every) kill_every="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    *) echo "soak: unknown option '$1'" >&2; exit 2 ;;
  esac
done
RANDOM=$seed

sys_require_root
sys_setup "sk$$" "$((domain - 180))"
sys_log "soak: $days simulated days at ${speedup}x, a kill every ${kill_every} s (seed $seed), 10 % loss, domain $domain, dir $SYS_DIR"

sys_profiles on

# The shipped config at this speed-up (the calibration beside it, as the config names it).
config="$SYS_DIR/iwm.yaml"
sed -E "s/^  speedup: [0-9.]+ /  speedup: $speedup /" "$root/config/iwm.yaml" >"$config"
cp "$root/config/calibration.yaml" "$SYS_DIR/"
grep -q "^  speedup: $speedup " "$config" || sys_fail "could not set sim.speedup in $config"
export IWM_CONFIG_DIR="$root/config" IWM_BUILD_DIR="$build_dir"
# The main loop below supervises the services as a deployment does (systemd's
# Restart=on-failure, deploy/launch.sh): one whose health watchdog exits 75 (a pair that never
# matched) is started again; any other exit fails the run. With 10 % loss a restarted peer's
# pairs can take long to match, so the watchdog waits 60 s before it asks for that.
export IWM_UNMATCHED_TIMEOUT_S=60
export XDG_STATE_HOME="$SYS_DIR/state"  # every service's command ledger: one per run
mkdir -p "$XDG_STATE_HOME"

sys_spawn "$SYS_WS" discovery fast-discovery-server -i 0 -l "$SYS_WS_IP" -p 11811
sys_wait_for "$SYS_DIR/discovery.log" "Server is running" 20 "$SYS_PID_discovery"
sys_loss 10

declare -A pid=() starts=() ns_of=() profile_of=()
for s in sim camera soil_surface arm probe; do ns_of[$s]="$SYS_WS"; profile_of[$s]="$SYS_DIR/workstation.xml"; done
for s in ugv scheduler; do ns_of[$s]="$SYS_UGV"; profile_of[$s]="$SYS_DIR/ugv.xml"; done
db="$SYS_DIR/iwm.db"
rss_log="$SYS_DIR/rss.txt"
: >"$rss_log"

start_service() {  # start_service NAME: (re)starts it in its namespace, log NAME.N.log
  local svc="$1" n=$((${starts[$1]:-0} + 1)) log
  starts[$svc]=$n
  log="$SYS_DIR/$svc.$n.log"
  if [ "$svc" = scheduler ]; then
    setsid ip netns exec "${ns_of[$svc]}" "$build_dir/services/scheduler/iwm_scheduler" \
      --domain "$domain" --config "$config" --profile "${profile_of[$svc]}" --database "$db" \
      --days "$days" --wait-for-graph 90 >"$log" 2>&1 &
  else
    setsid ip netns exec "${ns_of[$svc]}" "$build_dir/services/$svc/iwm_$svc" --domain "$domain" \
      --config "$config" --profile "${profile_of[$svc]}" >"$log" 2>&1 &
  fi
  pid[$svc]=$!
  SYS_PIDS+=($!)
  sys_wait_for "$log" " ready |graph ready|visit_resumed" 90 "${pid[$svc]}"
}
# The real process under `setsid ip netns exec` (ip execs it: the same pid).
rss_of() { awk '/^VmRSS/ {print $2}' "/proc/$1/status" 2>/dev/null; }

for s in sim camera soil_surface arm probe ugv; do start_service "$s"; done
sys_spawn "$SYS_UGV" replayer "$build_dir/tests/system/iwm_system_replayer" --domain "$domain" \
  --profile "$SYS_DIR/ugv.xml" --every 20 --name iwm_sim --output "$SYS_DIR/replayer.json"
start_service scheduler
sys_log "graph up; soaking"

victims=(ugv camera soil_surface arm probe scheduler)
round=()
kills=0
watchdog_restarts=0
wall_limit=$((SECONDS + days * 86400 / speedup + 600))
next_kill=$((SECONDS + kill_every))
next_rss=$SECONDS
while :; do
  if ! kill -0 "${pid[scheduler]}" 2>/dev/null; then
    wait "${pid[scheduler]}"
    rc=$?
    # A scheduler that exits by itself is done (day reached) or failed.
    break
  fi
  [ $SECONDS -lt $wall_limit ] || sys_fail "the run did not reach day $days in time"
  for s in sim camera soil_surface arm probe ugv; do
    kill -0 "${pid[$s]}" 2>/dev/null && continue
    wait "${pid[$s]}"
    src=$?
    [ "$src" -eq 75 ] || sys_fail "iwm_$s exited with $src by itself (log $SYS_DIR/$s.${starts[$s]}.log)"
    watchdog_restarts=$((watchdog_restarts + 1))
    start_service "$s"
    sys_log "$s exited 75 (its watchdog): started again (instance ${starts[$s]})"
  done
  if [ $SECONDS -ge $next_rss ]; then
    for s in "${!pid[@]}"; do
      r="$(rss_of "${pid[$s]}")"
      [ -n "$r" ] && echo "$s ${starts[$s]} $SECONDS $r" >>"$rss_log"
    done
    next_rss=$((SECONDS + 10))
  fi
  if [ $SECONDS -ge $next_kill ]; then
    # Every service in turn, in a shuffled order per round: each is killed at least once in a
    # run of 6 kills or more.
    if [ ${#round[@]} -eq 0 ]; then
      mapfile -t round < <(printf '%s\n' "${victims[@]}" | awk -v s="$RANDOM" 'BEGIN{srand(s)} {print rand() "\t" $0}' | sort | cut -f2)
    fi
    victim="${round[0]}"
    round=("${round[@]:1}")
    kill -KILL "${pid[$victim]}" 2>/dev/null
    wait "${pid[$victim]}" 2>/dev/null
    kills=$((kills + 1))
    "$root/deploy/shm-clean.sh" >/dev/null 2>&1
    t0=$SECONDS
    start_service "$victim"
    sys_log "kill $kills: $victim (SIGKILL), started again in $((SECONDS - t0)) s (instance ${starts[$victim]})"
    next_kill=$((SECONDS + kill_every))
  fi
  sleep 1
done
[ "$rc" -eq 0 ] || sys_fail "the scheduler exited with $rc"
sys_log "the scheduler reached day $days after $kills kills ($watchdog_restarts watchdog restarts)"
kill -TERM "$SYS_PID_replayer" 2>/dev/null
for _ in $(seq 1 50); do kill -0 "$SYS_PID_replayer" 2>/dev/null || break; sleep 0.2; done

# --- checks ---
q() { sqlite3 "$db" "$1"; }
open_visits="$(q "SELECT id FROM visits WHERE status='running'")"
[ -z "$open_visits" ] || sys_fail "visits left open: $open_visits"
away="$(q "SELECT id||' '||location FROM containers WHERE location!='slot'")"
[ -z "$away" ] || sys_fail "containers not in their slot: $away"
bad_belief="$(q "SELECT id FROM containers WHERE depletion_mm IS NULL OR variance_mm2 IS NULL OR
  abs(depletion_mm) > 1000 OR variance_mm2 < 0 OR variance_mm2 > 1e6")"
[ -z "$bad_belief" ] || sys_fail "beliefs not finite: $bad_belief"
completed="$(q "SELECT COUNT(*) FROM visits WHERE status='completed'")"
[ "$completed" -gt 0 ] || sys_fail "no visit completed"

# Time: visits in order and none past the last day (a forged clock 30 days ahead would show).
python3 - "$db" "$days" <<'PY' || sys_fail "the scheduler's time"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
starts = [r[0] for r in con.execute("SELECT started_s FROM visits ORDER BY rowid")]
assert starts == sorted(starts), f"visit start times go back: {starts}"
last_day = float(sys.argv[2]) + 1.0
assert all(s / 86400.0 <= last_day for s in starts), f"a visit after day {last_day}: {max(starts) / 86400:.1f}"
print(f"{len(starts)} visits over days {starts[0] / 86400:.2f}-{starts[-1] / 86400:.2f}, in order")
PY
refused="$(cat "$SYS_DIR"/scheduler.*.log | grep -c sim_clock_refused || true)"  # lines: rate-limited
[ "$refused" -gt 0 ] || sys_fail "no forged sim clock was refused (did the replayer run?)"
# The replayer calls itself iwm_sim: its clocks pass the name check and are refused as time
# going back or jumping ahead.
grep -qE 'sim_clock_refused.*reason="(backward|jump)' "$SYS_DIR"/scheduler.*.log ||
  sys_fail "no forged clock was refused as a backward step or a jump"

# Irrigation exactly once: the world's log, the database and every UGV instance agree.
db_applied="$(q "SELECT command_id FROM irrigations WHERE status='applied' ORDER BY command_id")"
sim_applied="$(sed -n 's/.*irrigation_applied.*command=\([^ ]*\).*/\1/p' "$SYS_DIR"/sim.*.log | sort)"
for _ in $(seq 1 60); do  # the last event may still be crossing the lossy link
  [ "$(echo "$sim_applied" | sort -u)" = "$db_applied" ] && break
  sleep 0.5
  sim_applied="$(sed -n 's/.*irrigation_applied.*command=\([^ ]*\).*/\1/p' "$SYS_DIR"/sim.*.log | sort)"
done
dups="$(echo "$sim_applied" | uniq -d)"
[ -z "$dups" ] || sys_fail "irrigation applied twice in the world: $dups"
[ "$db_applied" = "$sim_applied" ] ||
  sys_fail "the database's applied irrigations ($db_applied) differ from the world's ($sim_applied)"
ugv_twice="$(cat "$SYS_DIR"/ugv.*.log | grep -E "irrigation_event .*status=applied" |
  sed 's/.*command=\([^ ]*\).*/\1/' | sort | uniq -d)"
[ -z "$ugv_twice" ] || sys_fail "the UGV applied a command twice: $ugv_twice"
n_applied="$(echo -n "$db_applied" | grep -c . || true)"

# Memory: per service instance, RSS at the end of its life against 60 s into it.
python3 - "$rss_log" <<'PY' || sys_fail "resident memory grew"
import collections, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    svc, inst, t, rss = line.split()
    runs[(svc, int(inst))].append((int(t), int(rss)))
worst = []
for (svc, inst), samples in sorted(runs.items()):
    t0 = samples[0][0]
    warm = [r for t, r in samples if t - t0 >= 60]
    if len(warm) < 3:
        continue
    first, last = warm[0], warm[-1]
    growth = last - first
    worst.append((svc, inst, first // 1024, last // 1024, (samples[-1][0] - t0)))
    assert last <= first * 1.25 + 30 * 1024, f"{svc}#{inst}: {first // 1024} -> {last // 1024} MB"
for svc, inst, a, b, life in worst:
    print(f"rss {svc}#{inst}: {a} -> {b} MB over {life} s")
PY
in_pk="$(sys_counter link_in)" out_pk="$(sys_counter link_out)" dropped="$(sys_counter dropped)"
[ "${dropped:-0}" -gt 100 ] || sys_fail "nftables dropped only ${dropped:-0} packets"
[ -s "$SYS_DIR/replayer.json" ] || sys_fail "the replayer wrote no summary"
sys_log "replayed: $(python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(', '.join(f'{k} {v}' for k, v in j.items()))" "$SYS_DIR/replayer.json")"
sys_log "$completed visits completed, $n_applied irrigations applied once each, $kills kills ($(printf '%s\n' "${!starts[@]}" | while read -r s; do echo -n "$s x$((${starts[$s]} - 1)) "; done)), $refused sim_clock_refused log lines, veth in $in_pk / out $out_pk packets, $dropped dropped"
sys_log "PASS (soak)"
