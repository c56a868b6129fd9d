#!/usr/bin/env bash
# Two-host system test on one machine: a "workstation" and a "ugv" network namespace joined by
# a veth pair, a Fast DDS discovery server on the workstation, camera/soil_surface/arm/probe/sim
# on the workstation, ugv + scheduler on the UGV side, every DDS packet between them over the
# veth (UDP only: the generated cross-host profiles; shared memory stays inside a host).
#
#   tests/system/two_host.sh --case loss|cut --domain N --build-dir DIR [--visits K]
#
# loss: nftables drops 10 % of the link's packets both ways for the whole run.
# cut:  the link is cut (every packet dropped) for 10 s in the middle of the second visit.
# Passes when the scheduler completes every visit, its database has each visit's soil surface,
# measurements and assessment, every irrigation command was applied once (sim + UGV logs against
# the database), the link counters show the traffic crossed the veth, and (cut) the UGV side
# received nothing from the workstation during the cut (so no path bypassed the veth).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=netns.sh
. "$here/netns.sh"

case_name=loss
domain=200
build_dir="${IWM_BUILD_DIR:-$root/build}"
visits=3
loss_pct=10
cut_s=10
ugv_shm=on
while [ $# -gt 0 ]; do
  case "$1" in
    --case) case_name="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --visits) visits="$2"; shift 2 ;;
    --loss) loss_pct="$2"; shift 2 ;;
    --ugv-shm) ugv_shm="$2"; shift 2 ;;  # on: see whether shared memory bypasses the veth
    *) echo "two_host: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case "$case_name" in loss|cut) ;; *) echo "two_host: --case loss|cut" >&2; exit 2 ;; esac

sys_require_root
sys_setup "${case_name:0:3}$$" "$((domain - 180))"
sys_log "namespaces $SYS_WS ($SYS_WS_IP) and $SYS_UGV ($SYS_UGV_IP), domain $domain, work dir $SYS_DIR"

# Profiles as an installer would write them (deploy/gen-profile.sh), discovery server on the
# workstation, shared memory on both hosts, as shipped. Both namespaces see one /dev/shm, so
# shared memory could join them behind the veth's back; Fast DDS only uses it with participants
# of the same host id (derived from the interface addresses, which differ here as on two real
# computers). The cut case proves nothing bypassed the veth (--ugv-shm off rules it out).
sys_profiles "$ugv_shm"

config="$root/config/iwm.yaml"
export IWM_CONFIG_DIR="$root/config" IWM_BUILD_DIR="$build_dir"
# Services that persist what they executed (the probe) keep it under XDG_STATE_HOME: one per
# run, so request ids of an earlier run are not answered from its records.
export XDG_STATE_HOME="$SYS_DIR/state"
mkdir -p "$XDG_STATE_HOME"

sys_spawn "$SYS_WS" discovery fast-discovery-server -i 0 -l "$SYS_WS_IP" -p 11811
sys_wait_for "$SYS_DIR/discovery.log" "Server is running" 20 "$SYS_PID_discovery"

[ "$case_name" = loss ] && sys_loss "$loss_pct"

sys_spawn "$SYS_WS" ws_launch "$root/deploy/launch.sh" --domain "$domain" --config "$config" \
  --profile "$SYS_DIR/workstation.xml" --log-dir "$SYS_DIR/ws" \
  --services "sim camera soil_surface arm probe" --ready-timeout 90
sys_wait_for "$SYS_DIR/ws_launch.log" "graph running" 120 "$SYS_PID_ws_launch"
sys_log "workstation services ready"

# An outside subscriber on the UGV side (any DDS tool): what crossed the link and when.
# The arm state (100 Hz) is only needed to prove the cut; elsewhere it would add to the traffic.
obs_args=()
[ "$case_name" = cut ] || obs_args=(--no-arm-state)
sys_spawn "$SYS_UGV" observer "${IWM_OBSERVER:-$build_dir/tests/system/iwm_system_observer}" --domain "$domain" \
  --profile "$SYS_DIR/ugv.xml" --output "$SYS_DIR/observer.json" "${obs_args[@]}"

db="$SYS_DIR/iwm.db"
sys_spawn "$SYS_UGV" ugv_launch "$root/deploy/launch.sh" --domain "$domain" --config "$config" \
  --profile "$SYS_DIR/ugv.xml" --log-dir "$SYS_DIR/ugv" --services "ugv" --ready-timeout 90 -- \
  "$build_dir/services/scheduler/iwm_scheduler" --domain "$domain" --config "$config" \
  --profile "$SYS_DIR/ugv.xml" --database "$db" --visits "$visits" --wait-for-graph 60
launch_pid="$SYS_PID_ugv_launch"

cut_from="" cut_to=""
if [ "$case_name" = cut ]; then
  # Mid-visit: the second container has just been brought to the workstation.
  sys_wait_for "$SYS_DIR/ws/sim.log" "at_workstation.*value=true" 240 "$launch_pid"
  first="$(grep -m1 -E "at_workstation.*value=true" "$SYS_DIR/ws/sim.log")"
  until [ "$(grep -cE "at_workstation.*value=true" "$SYS_DIR/ws/sim.log")" -ge 2 ]; do
    kill -0 "$launch_pid" 2>/dev/null || sys_fail "the run ended before the second visit"
    sleep 0.2
  done
  sleep 1
  cut_from="$(date +%s.%N)"
  sys_cut
  sys_log "link cut for ${cut_s} s"
  sleep "$cut_s"
  sys_restore
  cut_to="$(date +%s.%N)"
  sys_log "link restored"
fi

deadline=$((SECONDS + 300))
while kill -0 "$launch_pid" 2>/dev/null; do
  [ $SECONDS -lt $deadline ] || sys_fail "the scheduler run did not finish in 300 s"
  sleep 0.5
done
wait "$launch_pid"
rc=$?
[ $rc -eq 0 ] || sys_fail "the UGV side (ugv + scheduler) exited with $rc"
sys_log "scheduler run finished"
kill -TERM "$SYS_PID_observer" 2>/dev/null
for _ in $(seq 1 50); do kill -0 "$SYS_PID_observer" 2>/dev/null || break; sleep 0.2; done
[ -s "$SYS_DIR/observer.json" ] || sys_fail "the observer wrote no summary"

# --- checks ---
q() { sqlite3 "$db" "$1"; }
completed="$(q "SELECT COUNT(*) FROM visits WHERE status='completed'")"
[ "$completed" = "$visits" ] || sys_fail "$completed of $visits visits completed"
# Every completed visit has its soil surface, sample and assessment persisted, and (loss) its
# probe reading. A cut during the hold loses the best-effort HOLD feedback, so the scheduler
# never asks the probe and assesses from the other modalities: reported, not failed.
missing="$(q "SELECT v.id FROM visits v WHERE v.status='completed' AND (
  (SELECT COUNT(*) FROM measurements m WHERE m.visit_id=v.id AND m.kind='soil_surface' AND m.status='ok')=0 OR
  (SELECT COUNT(*) FROM measurements m WHERE m.visit_id=v.id AND m.kind='sample')=0 OR
  (SELECT COUNT(*) FROM assessments a WHERE a.visit_id=v.id)!=1)")"
[ -z "$missing" ] || sys_fail "visits without their soil surface, sample or assessment: $missing"
no_probe="$(q "SELECT v.id FROM visits v WHERE v.status='completed' AND
  (SELECT COUNT(*) FROM measurements m WHERE m.visit_id=v.id AND m.kind='probe')=0")"
if [ -n "$no_probe" ]; then
  [ "$case_name" = cut ] || sys_fail "visits without a probe reading: $no_probe"
  sys_log "visits completed without a probe reading (cut during the hold): $no_probe"
fi
# Every soil surface the workstation published reached the scheduler's database.
published="$(sed -n 's/.* soil_surface request=\([^ ]*\) container=.*/\1/p' "$SYS_DIR/ws/soil_surface.log" | sort -u)"
received="$(q "SELECT request_id FROM measurements WHERE kind='soil_surface'" | sort -u)"
unreceived="$(comm -23 <(echo "$published") <(echo "$received"))"
[ -z "$unreceived" ] || sys_fail "soil surfaces published on the workstation but not in the database: $unreceived"
dup_meas="$(q "SELECT request_id FROM measurements GROUP BY kind, request_id HAVING COUNT(*)>1")"
[ -z "$dup_meas" ] || sys_fail "measurements stored twice: $dup_meas"
surfaces="$(q "SELECT COUNT(*) FROM measurements WHERE kind='soil_surface' AND status='ok'")"
assessments="$(q "SELECT COUNT(*) FROM assessments")"
sys_log "database: $completed visits completed, $surfaces soil surfaces ok, $assessments assessments"

# Irrigation: each command applied exactly once, by the UGV and in the simulated world.
# The world (on the workstation side) hears of the last irrigation over the lossy link.
sys_applied_once "$db" "$SYS_DIR/ws/sim.log"
db_applied="$SYS_DB_APPLIED"
ugv_exec="$(grep -E "irrigation_event .*status=applied" "$SYS_DIR/ugv/ugv.log" | wc -l)"
ugv_dup="$(grep -c "command_duplicate" "$SYS_DIR/ugv/ugv.log")"
n_applied="$(echo -n "$db_applied" | grep -c . || true)"
[ $((ugv_exec - ugv_dup)) -eq "$n_applied" ] ||
  sys_fail "the UGV executed $((ugv_exec - ugv_dup)) irrigations, the database has $n_applied"
sys_log "irrigations applied once each: $n_applied (UGV repeats answered from its record: $ugv_dup)"

# The traffic went over the veth, and loss/cut really dropped packets.
in_pk="$(sys_counter link_in)" out_pk="$(sys_counter link_out)" dropped="$(sys_counter dropped)"
sys_log "veth packets into the UGV side $in_pk ($(sys_counter_bytes link_in) bytes), out $out_pk ($(sys_counter_bytes link_out) bytes), dropped by nftables $dropped, over $visits visits"
[ "${in_pk:-0}" -gt 500 ] && [ "${out_pk:-0}" -gt 100 ] || sys_fail "too little traffic on the veth"
[ "${dropped:-0}" -gt 100 ] || sys_fail "nftables dropped only ${dropped:-0} packets"

python3 - "$SYS_DIR/observer.json" "$case_name" "${cut_from:-0}" "${cut_to:-0}" "$db" <<'PY' || sys_fail "observer checks"
import json, sqlite3, sys
obs = json.load(open(sys.argv[1]))
case, cut_from, cut_to, db = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
con = sqlite3.connect(db)
visited = {r[0] for r in con.execute("SELECT container_id FROM visits WHERE status='completed'")}
surf = obs["soil_surface"]
missing = visited - set(surf)
assert not missing, f"observer on the UGV side has no soil surface of {missing}"
assert visited <= set(obs["soil_assessment"]), "observer misses assessments"
print(f"observer: arm state samples {obs['arm_state']['count']}, soil surfaces of {sorted(surf)}")
# Every service said how it is on iwm/health, and was "ok" (each expected pair matched) at
# some point of the run; the last states are printed (services outliving the scheduler end
# degraded: their scheduler peer is gone).
health = obs["health"]
services = ["iwm_sim", "iwm_camera", "iwm_soil_surface", "iwm_arm", "iwm_probe", "iwm_ugv", "iwm_scheduler"]
missing = [s for s in services if s not in health]
assert not missing, f"no iwm/health from {missing}"
never_ok = [s for s in services if health[s]["ok"] == 0]
assert not never_ok, f"never ok: {[(s, health[s]['last_detail']) for s in never_ok]}"
for s in services:
    h = health[s]
    assert h["max_rss_mb"] > 1, f"{s}: no resident memory reported"
    print(f"health {s}: {h['samples']} samples, {h['ok']} ok, expects {h['expected']}, max RSS {h['max_rss_mb']:.0f} MB, last {h['last_state']}")
if case == "cut":
    # Arm state (100 Hz, workstation) must stop arriving during the cut: nothing bypasses the veth.
    times = obs["arm_state"]["times"]
    inside = [t for t in times if cut_from + 0.5 < t < cut_to - 0.5]
    after = [t for t in times if t > cut_to]
    print(f"cut {cut_to - cut_from:.1f} s: {len(inside)} arm states during it, {len(after)} after")
    assert not inside, "samples from the workstation arrived while the link was cut"
    assert after, "no arm state after the link came back"
PY
sys_log "PASS ($case_name)"
