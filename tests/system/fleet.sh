#!/usr/bin/env bash
# Fleet system test (issue 16): two UGVs in one domain, each a service instance with its own
# ugv_id, each on a network-namespace host of its own joined to the workstation's by its own
# veth (discovery server on the workstation):
#   workstation host: sim camera soil_surface arm probe and the scheduler
#                     (scheduler.fleet.ugvs [ugv1, ugv2], fleet.ugv_timeout_s 5)
#   UGV host 1:       the UGV "ugv1", every packet to and from it over its veth (counted)
#   UGV host 2:       the UGV "ugv2", over its own veth
# ugv1 runs the first visit and is killed with SIGKILL in the middle of one of its missions;
# it is started again (same ledger) 15 s later.
#
#   tests/system/fleet.sh --domain N --build-dir DIR [--visits K] [--kill-in return|fetch]
#
# --kill-in return (default): killed during the visit's return, the container on board. Passes
# when the scheduler takes ugv1 out of the plan (ugv_down) and its visit waits for it with the
# container; the visits in between go to ugv2; when ugv1 answers again its visit goes on and
# the container is brought back to its slot by ugv1 (the return interrupted by the kill is not
# run twice: a new return is sent); the run completes K visits.
# --kill-in fetch: killed during the visit's fetch (a UGV reports a container as carried only
# once the fetch ended: it is still in its slot). Passes when that visit fails with the reason,
# the container is re-planned and visited by ugv2, and ugv1 runs nothing of the failed visit
# after its restart; the scheduler's exit status is 1 (one visit of K failed) with that visit
# as its first failure.
# Both: every container ends in its slot in the scheduler's database and none at the
# workstation in the world; every irrigation is applied exactly once (database, world, UGV
# logs); no UGV ran a mission or command addressed to the other.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=netns.sh
. "$here/netns.sh"

domain=206
build_dir="${IWM_BUILD_DIR:-$root/build}"
visits=4
down_s=15
kill_in=return
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --visits) visits="$2"; shift 2 ;;
    --kill-in) kill_in="$2"; shift 2 ;;
    -h|--help) sed -n '2,27p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "fleet: unknown option '$1'" >&2; exit 2 ;;
  esac
done

case "$kill_in" in return|fetch) ;; *) echo "fleet: --kill-in return|fetch" >&2; exit 2 ;; esac
sys_require_root
sys_setup "flt$$" "$((domain - 180))"
sys_add_host "flt$$" "$((domain - 179))"
sys_log "namespaces $SYS_WS ($SYS_WS_IP) and $SYS_UGV ($SYS_UGV_IP), domain $domain, work dir $SYS_DIR"
# No shared memory on the UGV host: a restarted ugv1 is found over UDP only.
sys_profiles off
"$root/deploy/gen-profile.sh" --role ugv --address "$SYS_H3_IP" --discovery-server "$SYS_SERVER" \
  --shm off --output "$SYS_DIR/ugv2.xml" || sys_fail "gen-profile ugv2"
sys_log "ugv2's host $SYS_H3 ($SYS_H3_IP)"

# The workstation's config: the second UGV's id, the fleet and a short timeout. ugv1 runs the
# shipped config (ugv_id ugv1). The calibration file is found next to the config.
cp -r "$root/config" "$SYS_DIR/config"
ws_config="$SYS_DIR/config/iwm.yaml"
sed -i -e 's/^  ugv_id: ugv1$/  ugv_id: ugv2/' -e 's/^    ugvs: \[ugv1\]/    ugvs: [ugv1, ugv2]/' \
  -e 's/^    ugv_timeout_s: 20.0/    ugv_timeout_s: 5.0/' "$ws_config"
grep -q '^  ugv_id: ugv2$' "$ws_config" && grep -q 'ugvs: \[ugv1, ugv2\]' "$ws_config" &&
  grep -q 'ugv_timeout_s: 5.0' "$ws_config" || sys_fail "could not write the workstation's config"
export IWM_CONFIG_DIR="$root/config" IWM_BUILD_DIR="$build_dir"
export XDG_STATE_HOME="$SYS_DIR/state-ws"
mkdir -p "$XDG_STATE_HOME" "$SYS_DIR/state-ugv1" "$SYS_DIR/state-ugv2"

sys_spawn "$SYS_WS" discovery fast-discovery-server -i 0 -l "$SYS_WS_IP" -p 11811
sys_wait_for "$SYS_DIR/discovery.log" "Server is running" 20 "$SYS_PID_discovery"

# ugv1 on its own host, under a supervisor as a deployment has (exit 75: its watchdog asks for
# a fresh participant). Its ledger (what it ran, where it is) survives the kill.
ugv1_runs=0
start_ugv1() {
  ugv1_runs=$((ugv1_runs + 1))
  sys_spawn "$SYS_UGV" "ugv1_$ugv1_runs" env XDG_STATE_HOME="$SYS_DIR/state-ugv1" bash -c '
    while :; do
      "$0" --domain "$1" --config "$2" --profile "$3"; rc=$?
      [ $rc -eq 75 ] || exit $rc
      sleep 2
    done' "$build_dir/services/ugv/iwm_ugv" "$domain" "$root/config/iwm.yaml" "$SYS_DIR/ugv.xml"
  eval "ugv1_pid=\$SYS_PID_ugv1_$ugv1_runs"
}
start_ugv1
sys_wait_for "$SYS_DIR/ugv1_1.log" "ready.*ugv_id=ugv1" 60 "$ugv1_pid"
# ugv2 on the other UGV host (the workstation's config: ugv_id ugv2).
sys_spawn "$SYS_H3" ugv2 env XDG_STATE_HOME="$SYS_DIR/state-ugv2" \
  "$build_dir/services/ugv/iwm_ugv" --domain "$domain" --config "$ws_config" --profile "$SYS_DIR/ugv2.xml"
sys_wait_for "$SYS_DIR/ugv2.log" "ready.*ugv_id=ugv2" 60 "$SYS_PID_ugv2"

db="$SYS_DIR/iwm.db"
sys_spawn "$SYS_WS" ws_launch "$root/deploy/launch.sh" --domain "$domain" --config "$ws_config" \
  --profile "$SYS_DIR/workstation.xml" --log-dir "$SYS_DIR/ws" \
  --services "sim camera soil_surface arm probe" --ready-timeout 90 -- \
  "$build_dir/services/scheduler/iwm_scheduler" --domain "$domain" --config "$ws_config" \
  --profile "$SYS_DIR/workstation.xml" --database "$db" --visits "$visits" --wait-for-graph 60
launch_pid="$SYS_PID_ws_launch"

# The first visit goes to ugv1 (both at home: the fleet's first member). Kill it in the middle
# of that visit's return (the container on board) or fetch.
mission="$(echo "$kill_in" | tr a-z A-Z)"
active_re="mission_state mission=v[0-9]+-[^ ]*$kill_in[^ ]* type=$mission state=ACTIVE"
sys_wait_for "$SYS_DIR/ugv1_1.log" "$active_re" 300 "$launch_pid"
[ "$kill_in" = return ] && sleep 0.3
line="$(grep -m1 -E "$active_re" "$SYS_DIR/ugv1_1.log")"
first_visit="$(echo "$line" | sed -n 's/.*mission=\(v[0-9]*-[^/]*\)\/.*/\1/p')"
first_container="${first_visit#v*-}"
carried="$(echo "$line" | sed -n 's/.* carrying=\([^ ]*\).*/\1/p')"
[ -n "$first_visit" ] || sys_fail "cannot read the mission of ugv1: $line"
[ "$kill_in" = fetch ] || [ -n "$carried" ] || sys_fail "ugv1 carries nothing on its return: $line"
grep -q "mission=$first_visit/[^ ]*$kill_in[^ ]* type=$mission state=SUCCEEDED" "$SYS_DIR/ugv1_1.log" &&
  sys_fail "the $kill_in of $first_visit ended before the kill (too fast to test)"
kill -KILL -- "-$ugv1_pid"
{ wait "$ugv1_pid"; } 2>/dev/null  # reaped here, so the shell does not report it "Killed"
killed_at="$(date +%s)"
sys_log "ugv1 killed with SIGKILL during the $kill_in of $first_visit (carrying: ${carried:-nothing})"

sched_log="$SYS_DIR/ws_launch.log"
sys_wait_for "$sched_log" "UGV ugv1 silent for" 30 "$launch_pid"
if [ "$kill_in" = return ]; then
  sys_wait_for "$sched_log" "\\[$first_visit\\] return: UGV ugv1 stopped answering with $carried" 10 "$launch_pid"
  sys_log "the scheduler took ugv1 out of the plan; $first_visit waits for it"
else
  sys_wait_for "$sched_log" "\\[$first_visit\\] visit failed: UGV ugv1 stopped answering during the fetch" 10 "$launch_pid"
  sys_log "the scheduler took ugv1 out of the plan; $first_visit failed, $first_container is re-planned"
fi
# The next visit goes to ugv2 while ugv1 is down.
sys_wait_for "$sched_log" "visit starts \\(day [0-9.]+, ugv2\\)" 120 "$launch_pid"
sys_log "a visit started with ugv2"
while [ $(($(date +%s) - killed_at)) -lt "$down_s" ]; do sleep 0.5; done
start_ugv1
if [ "$kill_in" = return ]; then
  sys_wait_for "$SYS_DIR/ugv1_2.log" "state_restored.*carrying=$carried" 60 "$ugv1_pid"
  sys_log "ugv1 started again: it says it carries $carried"
else
  sys_wait_for "$SYS_DIR/ugv1_2.log" "ready.*ugv_id=ugv1" 60 "$ugv1_pid"
  sys_log "ugv1 started again"
fi

deadline=$((SECONDS + 400))
while kill -0 "$launch_pid" 2>/dev/null; do
  [ $SECONDS -lt $deadline ] || sys_fail "the scheduler run did not finish in 400 s"
  sleep 0.5
done
wait "$launch_pid"
rc=$?
if [ "$kill_in" = return ]; then
  [ $rc -eq 0 ] || sys_fail "the workstation side (services + scheduler) exited with $rc"
else
  [ $rc -eq 1 ] || sys_fail "the workstation side exited with $rc (1 expected: one visit failed)"
  grep -q "summary: .* 1 failed, .*first failure: $first_visit: UGV ugv1 stopped answering during the fetch" "$sched_log" ||
    sys_fail "the scheduler's summary does not name $first_visit's lost fetch as its only failure"
fi
sys_log "scheduler run finished"

# --- checks ---
q() { sqlite3 "$db" "$1"; }
grep -q "UGV ugv1 answers: in the plan" "$sched_log" || sys_fail "the scheduler never counted ugv1 back in"
[ "$(q "SELECT ugv_id FROM visit_ugvs WHERE visit_id='$first_visit'")" = ugv1 ] ||
  sys_fail "$first_visit is not recorded as ugv1's"
status="$(q "SELECT status FROM visits WHERE id='$first_visit'")"
if [ "$kill_in" = return ]; then
  grep -qE "\\[$first_visit\\] .*resumed after UGV ugv1 answered again" "$sched_log" ||
    sys_fail "$first_visit did not go on when ugv1 answered again"
  [ "$status" = completed ] || sys_fail "$first_visit ended '$status', not completed"
  # Its container was brought back by ugv1: the interrupted return answered "not run again"
  # from the ledger, a new one ran and succeeded.
  grep -qE "mission_refused mission=$first_visit/[^ ]*return[^ ]* state=FAILED reason=\"interrupted by a restart" "$SYS_DIR/ugv1_2.log" ||
    sys_fail "ugv1 did not answer the interrupted return from its ledger"
  grep -qE "mission=$first_visit/r[0-9]+\\.[^ ]*return[^ ]* type=RETURN state=SUCCEEDED" "$SYS_DIR/ugv1_2.log" ||
    sys_fail "ugv1 did not bring $carried back"
  sys_log "$first_visit went on with ugv1 after its restart; $carried is back in its slot"
else
  [ "$status" = failed ] || sys_fail "$first_visit ended '$status', not failed"
  ! grep -q "mission=$first_visit/" "$SYS_DIR/ugv1_2.log" ||
    sys_fail "ugv1 ran something of the failed $first_visit after its restart"
  again="$(q "SELECT v.id FROM visits v JOIN visit_ugvs u ON u.visit_id=v.id WHERE v.container_id='$first_container' AND v.id!='$first_visit' AND v.status='completed' AND u.ugv_id='ugv2'")"
  [ -n "$again" ] || sys_fail "$first_container was not visited again by ugv2"
  sys_log "$first_visit failed; $first_container re-planned and visited by ugv2 ($again)"
fi
# The visits while ugv1 was down went to ugv2.
by_ugv2="$(q "SELECT COUNT(*) FROM visit_ugvs u JOIN visits v ON v.id=u.visit_id WHERE u.ugv_id='ugv2' AND v.status='completed'")"
[ "${by_ugv2:-0}" -ge 1 ] || sys_fail "no visit was completed by ugv2"
completed="$(q "SELECT COUNT(*) FROM visits WHERE status='completed'")"
expected=$visits
[ "$kill_in" = fetch ] && expected=$((visits - 1))
[ "$completed" -ge "$expected" ] || sys_fail "$completed visits completed, expected $expected"
q "SELECT v.id, v.container_id, u.ugv_id, v.status FROM visits v LEFT JOIN visit_ugvs u ON u.visit_id=v.id ORDER BY v.started_s" |
  sed 's/^/  visit /'
off="$(q "SELECT id || ':' || location FROM containers WHERE location!='slot'")"
[ -z "$off" ] || sys_fail "containers not in their slot in the database: $off"
# The world: no container left at the workstation (each container's last at_workstation value).
left="$(sed -n 's/.*at_workstation container=\([^ ]*\) value=\([a-z]*\).*/\1 \2/p' "$SYS_DIR/ws/sim.log" |
  awk '{v[$1]=$2} END {for (c in v) if (v[c]=="true") print c}')"
[ -z "$left" ] || sys_fail "the world has containers at the workstation at the end: $left"

# Irrigation: each command applied exactly once, by the UGV it was addressed to, and in the world.
sys_applied_once "$db" "$SYS_DIR/ws/sim.log"
db_applied="$SYS_DB_APPLIED"
unsettled="$(q "SELECT command_id FROM irrigations WHERE status='commanded'")"
[ -z "$unsettled" ] || sys_fail "irrigations never confirmed: $unsettled"
executed() { cat "$@" | grep -E "irrigation_event .*status=applied" | grep -v command_duplicate |
  sed -n 's/.*command=\([^ ]*\).*/\1/p' | sort; }
ugv_exec="$(executed "$SYS_DIR"/ugv1_*.log "$SYS_DIR/ugv2.log")"
[ -z "$(echo "$ugv_exec" | uniq -d)" ] || sys_fail "a UGV executed an irrigation twice: $(echo "$ugv_exec" | uniq -d)"
[ "$ugv_exec" = "$db_applied" ] || sys_fail "the UGVs executed ($ugv_exec), the database has ($db_applied)"
# Every command and mission ran on the UGV it was addressed to (the other ignored it).
for ugv in ugv1 ugv2; do
  [ $ugv = ugv1 ] && logs=("$SYS_DIR"/ugv1_*.log) || logs=("$SYS_DIR/ugv2.log")
  ran="$(cat "${logs[@]}" | sed -n 's/.*mission_state mission=\(v[0-9]*-[^ ]*\) .*state=SUCCEEDED.*/\1/p' | sort -u)"
  for id in $ran; do
    v="${id%%/*}"
    owner="$(q "SELECT ugv_id FROM visit_ugvs WHERE visit_id='$v'")"
    [ "$owner" = "$ugv" ] || sys_fail "$ugv ran $id of $v, which is $owner's"
  done
done
n_applied="$(echo -n "$db_applied" | grep -c . || true)"
sys_log "irrigations applied once each: $n_applied; every mission ran on the UGV it named"
in_pk="$(sys_counter link_in)" out_pk="$(sys_counter link_out)"
sys_log "veth packets into ugv1's host $in_pk, out $out_pk"
[ "${in_pk:-0}" -gt 200 ] && [ "${out_pk:-0}" -gt 100 ] || sys_fail "too little traffic on the veth"
h3_stat() { ip netns exec "$SYS_H3" cat "/sys/class/net/$SYS_VETH_H3/statistics/$1"; }
h3_rx="$(h3_stat rx_packets)" h3_tx="$(h3_stat tx_packets)"
sys_log "veth packets into ugv2's host $h3_rx, out $h3_tx"
[ "${h3_rx:-0}" -gt 200 ] && [ "${h3_tx:-0}" -gt 100 ] || sys_fail "too little traffic on ugv2's veth"
sys_log "PASS"
