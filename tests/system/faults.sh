#!/usr/bin/env bash
# Fault test: the graph on one host (loopback profile), a multi-visit scheduler run, and in each
# visit services killed with SIGKILL mid-visit and started again (--kills: one word per visit,
# services joined by '+'; default camera+soil_surface, arm+probe, ugv+sim; "scheduler", last
# only, kills the scheduler mid-visit and starts it again on its database for one more visit:
# the interrupted visit is resumed or closed, nothing it had stored is lost, no container is
# left at the workstation). Passes when the run completes every visit, every soil surface the
# scheduler acknowledged is in its database, no irrigation is applied twice, and a subscriber
# that joins late (before the last visit) gets the latest soil surface, assessment and status of
# every container visited so far (transient local).
#
#   tests/system/faults.sh --domain N --build-dir DIR [--shm-clean on|off]
#
# --shm-clean off restarts without removing the killed process's Fast DDS shared-memory files
# (to measure whether Fast DDS 2.9.1 copes with them; docs/deploy.md has the result).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=netns.sh
. "$here/netns.sh"

domain=203
build_dir="${IWM_BUILD_DIR:-$root/build}"
shm_clean=on
kills="camera+soil_surface arm+probe ugv+sim"
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --shm-clean) shm_clean="$2"; shift 2 ;;
    --kills) kills="$2"; shift 2 ;;
    *) echo "faults: unknown option '$1'" >&2; exit 2 ;;
  esac
done
read -r -a kill_list <<<"$kills"
visits=${#kill_list[@]}

SYS_DIR="$(mktemp -d /tmp/iwm-faults.XXXXXX)"
trap sys_cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
export IWM_CONFIG_DIR="$root/config"
# Each service runs under the supervisor a deployment has (systemd's Restart=on-failure,
# deploy/launch.sh): when its health watchdog exits 75 (a writer/reader pair that never
# matched: a restarted peer's pairs have stayed unmatched for over 60 s after a SIGKILL here)
# it is started again after 2 s on a fresh participant, its log continued. The watchdog keeps
# its shipped timeout (20 s).
# Services that persist what they executed (the probe) keep it under XDG_STATE_HOME: one per
# run, so request ids of an earlier run are not answered from its records.
export XDG_STATE_HOME="$SYS_DIR/state"
mkdir -p "$XDG_STATE_HOME"
config="$root/config/iwm.yaml"
profile="$root/config/dds/loopback.xml"
observer="${IWM_OBSERVER:-$build_dir/tests/system/iwm_system_observer}"
sys_log "domain $domain, $visits visits, kills: $kills, shm clean on restart: $shm_clean, dir $SYS_DIR"

declare -A pid=() sup=() starts=()
start_service() {  # start_service NAME: (re)starts iwm_NAME, log NAME.N.log
  local svc="$1" n=$((${starts[$1]:-0} + 1))
  starts[$svc]=$n
  local log="$SYS_DIR/$svc.$n.log" pidfile="$SYS_DIR/$svc.pid"
  rm -f "$pidfile"
  (
    child=""
    trap '[ -n "$child" ] && kill -TERM "$child" 2>/dev/null; exit 143' TERM INT
    while :; do
      "$build_dir/services/$svc/iwm_$svc" --domain "$domain" --config "$config" \
        --profile "$profile" >>"$log" 2>&1 &
      child=$!
      echo "$child" >"$pidfile"
      wait "$child"
      rc=$?
      [ "$rc" -eq 75 ] || exit "$rc"
      echo "faults.sh: iwm_$svc exited 75 (its watchdog), started again in 2 s" >>"$log"
      sleep 2
    done
  ) &
  sup[$svc]=$!
  SYS_PIDS+=($!)
  local waited=0
  until [ -s "$pidfile" ] || [ $waited -ge 50 ]; do sleep 0.1; waited=$((waited + 1)); done
  pid[$svc]="$(cat "$pidfile")"
  sys_wait_for "$log" " ready " 60 "${pid[$svc]}"
}
kill_service() {  # kill_service NAME: SIGKILL, the supervisor first so that it does not restart it
  local svc="$1"
  kill -KILL "${sup[$svc]}" 2>/dev/null
  wait "${sup[$svc]}" 2>/dev/null
  kill -KILL "$(cat "$SYS_DIR/$svc.pid")" 2>/dev/null
  while kill -0 "$(cat "$SYS_DIR/$svc.pid")" 2>/dev/null; do sleep 0.05; done
}
for svc in sim ugv camera soil_surface arm probe; do start_service "$svc"; done
sys_log "graph ready"

db="$SYS_DIR/iwm.db"
sched_log="$SYS_DIR/scheduler.log"
start_scheduler() {  # start_scheduler VISITS LOG
  "$build_dir/services/scheduler/iwm_scheduler" --domain "$domain" --config "$config" \
    --profile "$profile" --database "$db" --visits "$1" --wait-for-graph 60 >"$2" 2>&1 &
  sched=$!
  SYS_PIDS+=($sched)
}
start_scheduler "$visits" "$sched_log"

# Where in a visit each service is killed: when it is in use.
trigger_of() {
  case "$1" in
    camera|soil_surface|sim) echo "capture: camera captures" ;;
    arm|probe|ugv|scheduler) echo "sample: arm inserts" ;;
  esac
}
late_expect=""
for i in "${!kill_list[@]}"; do
  group="${kill_list[$i]}"
  first="${group%%+*}"
  v="$(printf 'v%05d' $((i + 1)))"
  if [ $((i + 1)) -eq "$visits" ] && [ $visits -gt 1 ]; then
    # Before the last visit: a late-joining subscriber must get every visited container's data.
    sys_wait_for "$SYS_DIR/scheduler.log" "^\[$v-[^]]*\] visit starts" 240 "$sched"
    late_expect="$(sqlite3 "$db" "SELECT group_concat(DISTINCT container_id) FROM visits WHERE status='completed'")"
    "$observer" --domain "$domain" --profile "$profile" --timeout 8 \
      --output "$SYS_DIR/late.json" >"$SYS_DIR/late.log" 2>&1 &
    late_pid=$!
    SYS_PIDS+=($late_pid)
  fi
  sys_wait_for "$SYS_DIR/scheduler.log" "^\[$v-[^]]*\] $(trigger_of "$first")" 240 "$sched"
  sleep 0.3
  if [ "$group" = scheduler ]; then
    [ $((i + 1)) -eq "$visits" ] || sys_fail "--kills: scheduler must be the last"
    kill -KILL "$sched"
    wait "$sched" 2>/dev/null
    # What the killed scheduler had committed: all of it must still be there at the end.
    sqlite3 "$db" "SELECT kind||' '||request_id||' '||status FROM measurements ORDER BY 1" >"$SYS_DIR/stored_before.txt"
    sqlite3 "$db" "SELECT visit_id||' '||container_id FROM assessments ORDER BY 1" >>"$SYS_DIR/stored_before.txt"
    sys_log "visit $v: killed the scheduler (SIGKILL) with $(wc -l <"$SYS_DIR/stored_before.txt") rows stored"
    [ "$shm_clean" = on ] && "$root/deploy/shm-clean.sh" >/dev/null 2>&1
    sched_log="$SYS_DIR/scheduler.2.log"
    start_scheduler 1 "$sched_log"
    sys_wait_for "$sched_log" "visit_resumed|visit_interrupted|container_recovery" 90 "$sched"
    sys_log "visit $v: scheduler restarted: $(grep -oE "(visit_resumed|visit_interrupted|container_recovery).*" "$sched_log" | head -1)"
    continue
  fi
  for svc in ${group//+/ }; do kill_service "$svc"; done
  sys_log "visit $v: killed ${group//+/ } (SIGKILL); $(ls /dev/shm | grep -c fastrtps) Fast DDS shm files"
  [ "$shm_clean" = on ] && "$root/deploy/shm-clean.sh" >/dev/null 2>&1
  t0=$SECONDS
  for svc in ${group//+/ }; do start_service "$svc"; done
  sys_log "visit $v: ${group//+/ } restarted, ready after $((SECONDS - t0)) s"
done

deadline=$((SECONDS + 300))
while kill -0 "$sched" 2>/dev/null; do
  [ $SECONDS -lt $deadline ] || sys_fail "the scheduler did not finish in 300 s"
  sleep 0.5
done
wait "$sched"
rc=$?
cat "$SYS_DIR"/scheduler*.log | grep -E "visit (completed|abandoned|failed)|closed after|summary"
[ $rc -eq 0 ] || sys_fail "the scheduler exited with $rc"

q() { sqlite3 "$db" "$1"; }
if [ -f "$SYS_DIR/stored_before.txt" ]; then
  q "SELECT kind||' '||request_id||' '||status FROM measurements ORDER BY 1" >"$SYS_DIR/stored_after.txt"
  q "SELECT visit_id||' '||container_id FROM assessments ORDER BY 1" >>"$SYS_DIR/stored_after.txt"
  lost="$(comm -23 <(sort "$SYS_DIR/stored_before.txt") <(sort "$SYS_DIR/stored_after.txt"))"
  [ -z "$lost" ] || sys_fail "rows stored before the scheduler was killed are gone: $lost"
  away="$(q "SELECT id FROM containers WHERE location!='slot'")"
  [ -z "$away" ] || sys_fail "containers left away from their slot after the restart: $away"
  sys_log "scheduler restart: $(wc -l <"$SYS_DIR/stored_before.txt") stored rows kept, every container back in its slot"
fi
completed="$(q "SELECT COUNT(*) FROM visits WHERE status='completed'")"
[ "$completed" -ge "$visits" ] || sys_fail "$completed of $visits visits completed: $(q "SELECT id||' '||status||' '||reason FROM visits WHERE status!='completed'")"
# Every soil surface the scheduler reported found is in its database, once.
found="$(cat "$SYS_DIR"/scheduler*.log | grep -c "capture: soil surface found")"
stored="$(q "SELECT COUNT(*) FROM measurements WHERE kind='soil_surface' AND status='ok'")"
[ "$found" = "$stored" ] || sys_fail "scheduler acknowledged $found soil surfaces, database has $stored"
without="$(q "SELECT v.id FROM visits v WHERE v.status='completed' AND (SELECT COUNT(*) FROM assessments a WHERE a.visit_id=v.id)!=1")"
[ -z "$without" ] || sys_fail "visits without exactly one assessment: $without"
# No irrigation applied twice, whichever instance of the sim or the UGV saw the command.
dups="$(cat "$SYS_DIR"/sim.*.log | sed -n 's/.*irrigation_applied.*command=\([^ ]*\).*/\1/p' | sort | uniq -d)"
[ -z "$dups" ] || sys_fail "irrigation applied twice in the world: $dups"
ugv_runs="$(cat "$SYS_DIR"/ugv.*.log | grep -E "irrigation_event .*status=applied" | sed 's/.*command=\([^ ]*\).*/\1/' | sort | uniq -c | awk '$1>1')"
ugv_dup="$(cat "$SYS_DIR"/ugv.*.log | grep -c command_duplicate)"
[ -z "$ugv_runs" ] || [ "$ugv_dup" -gt 0 ] || sys_fail "the UGV applied a command twice: $ugv_runs"
applied="$(q "SELECT COUNT(*) FROM irrigations WHERE status='applied'")"
sys_log "$completed visits completed, $stored soil surfaces stored, $applied irrigations applied once each"

if [ -n "$late_expect" ]; then
  wait "$late_pid"
  # Assessments and statuses come from the scheduler (never restarted here): all of them. A soil
  # surface is only still offered if the soil_surface instance that published it is alive: one
  # published by a killed instance is gone from DDS (transient local lives in the writer), which
  # is a known gap (docs/deploy.md), reported here; the scheduler's database keeps it.
  python3 - "$SYS_DIR" "$late_expect" "${starts[soil_surface]}" <<'PY' || sys_fail "late joiner checks"
import glob, json, re, sys
d, expect, current = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
late = json.load(open(f"{d}/late.json"))
for topic in ("soil_assessment", "container_status"):
    missing = [c for c in expect if c not in late[topic]]
    assert not missing, f"late joiner has no {topic} of {missing}"
last = {}  # container -> soil_surface instance that published its latest surface
for n in range(1, current + 1):
    for line in open(f"{d}/soil_surface.{n}.log"):
        m = re.search(r" soil_surface request=\S+ container=(\S+) status=", line)
        if m:
            last[m.group(1)] = n
lost = sorted(c for c in expect if last.get(c) != current)
live = [c for c in expect if last.get(c) == current]
missing = [c for c in live if c not in late["soil_surface"]]
assert not missing, f"late joiner has no soil surface of {missing} (published by the live instance)"
print(f"late joiner: assessments+status of {expect}; surfaces of {live}; "
      f"surfaces published only by a killed soil_surface (known gap): {lost}")
PY
fi
sys_log "PASS"
