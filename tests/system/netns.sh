#!/usr/bin/env bash
# Helpers of the system tests (sourced): two network namespaces joined by a veth pair, nftables
# loss and cuts on the UGV end, process bookkeeping, and a cleanup that always runs.
#
# After `sys_setup NAME INDEX`: $SYS_WS / $SYS_UGV are the namespaces, $SYS_WS_IP / $SYS_UGV_IP
# their addresses (10.77.INDEX.1 / .2), $SYS_VETH_UGV the UGV end, $SYS_DIR a work directory.

sys_log() { echo "[$(date -u +%H:%M:%S)] $*"; }
sys_fail() { echo "[$(date -u +%H:%M:%S)] FAIL: $*" >&2; exit 1; }

# Root is needed for namespaces; without it the test is skipped (77), except in CI.
sys_require_root() {
  if [ "$(id -u)" != 0 ] || ! command -v ip >/dev/null || ! command -v nft >/dev/null; then
    if [ "${CI:-}" = true ]; then
      echo "system test needs root, ip and nft (CI=true: failing instead of skipping)" >&2
      exit 1
    fi
    echo "SKIP: system test needs root, iproute2 and nftables (network namespaces)" >&2
    exit 77
  fi
}

SYS_PIDS=()
SYS_KEEP="${IWM_SYSTEM_KEEP:-0}"

sys_cleanup() {
  local rc=$?
  set +e
  local pid
  for pid in "${SYS_PIDS[@]}"; do kill -TERM -- "-$pid" 2>/dev/null || kill -TERM "$pid" 2>/dev/null; done
  local deadline=$((SECONDS + 12))
  for pid in "${SYS_PIDS[@]}"; do
    while kill -0 "$pid" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.2; done
    kill -KILL -- "-$pid" 2>/dev/null || kill -KILL "$pid" 2>/dev/null
  done
  # Anything still inside the namespaces (a service started by a restart path).
  local ns
  for ns in "${SYS_WS:-}" "${SYS_UGV:-}" "${SYS_H3:-}"; do
    [ -n "$ns" ] || continue
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
    ip netns del "$ns" 2>/dev/null
  done
  # nft tables live in the namespaces and went with them; the veth pair too.
  ip link del "${SYS_VETH_WS:-none}" 2>/dev/null
  ip link del "${SYS_VETH_H3_WS:-none}" 2>/dev/null
  # Every process of the test is gone (system tests run serially): no age limit needed.
  "$(dirname "${BASH_SOURCE[0]}")/../../deploy/shm-clean.sh" --min-age 0 >/dev/null 2>&1
  if [ $rc -ne 0 ] && [ -n "${SYS_DIR:-}" ]; then
    echo "--- logs of the failed run (${SYS_DIR}) ---" >&2
    local f
    for f in "$SYS_DIR"/*.log "$SYS_DIR"/*/*.log; do
      [ -f "$f" ] || continue
      echo "== $f (last 15 lines)" >&2
      tail -n 15 "$f" >&2
    done
  fi
  if [ "$SYS_KEEP" != 1 ] && [ -n "${SYS_DIR:-}" ]; then rm -rf "$SYS_DIR"; fi
  exit $rc
}

# Namespaces of an earlier run that was killed outright (SIGKILL skips the EXIT trap): their
# names end in the pid of the script that made them.
sys_remove_stale() {
  local ns pid p
  for ns in $(ip netns list 2>/dev/null | grep -oE '^iwm-(ws|ugv)-[a-z]+[0-9]+'); do
    pid="$(echo "$ns" | grep -oE '[0-9]+$')"
    kill -0 "$pid" 2>/dev/null && continue
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
    ip netns del "$ns" 2>/dev/null && echo "removed the namespace $ns of a dead run"
  done
}

# sys_setup NAME INDEX: namespaces iwm-ws-NAME and iwm-ugv-NAME, veth 10.77.INDEX.0/24.
sys_setup() {
  local name="$1" index="$2"
  SYS_WS="iwm-ws-$name"
  SYS_UGV="iwm-ugv-$name"
  SYS_VETH_WS="iwmw$name"
  SYS_VETH_UGV="iwmu$name"
  SYS_WS_IP="10.77.$index.1"
  SYS_UGV_IP="10.77.$index.2"
  SYS_DIR="$(mktemp -d "/tmp/iwm-system-$name.XXXXXX")"
  sys_remove_stale
  trap sys_cleanup EXIT
  trap 'exit 130' INT
  trap 'exit 143' TERM
  ip netns add "$SYS_WS" || sys_fail "cannot create namespace $SYS_WS"
  ip netns add "$SYS_UGV" || sys_fail "cannot create namespace $SYS_UGV"
  ip -n "$SYS_WS" link set lo up
  sys_veth "$SYS_WS" "$SYS_VETH_WS" "$SYS_WS_IP" "$SYS_UGV" "$SYS_VETH_UGV" "$SYS_UGV_IP"
  ip -n "$SYS_UGV" route get "$SYS_WS_IP" 2>/dev/null | grep -q "dev $SYS_VETH_UGV" ||
    sys_fail "no route over the veth from $SYS_UGV to $SYS_WS_IP"
  # Counters of every packet over the link, and a (yet empty) chain for loss and cuts.
  ip netns exec "$SYS_UGV" nft -f - <<NFT || sys_fail "cannot load nftables rules"
table inet iwm_link {
  chain input {
    type filter hook input priority 0; policy accept;
    iifname "$SYS_VETH_UGV" counter name link_in
    iifname "$SYS_VETH_UGV" jump faults
  }
  chain output {
    type filter hook output priority 0; policy accept;
    oifname "$SYS_VETH_UGV" counter name link_out
    oifname "$SYS_VETH_UGV" jump faults
  }
  counter link_in {}
  counter link_out {}
  counter dropped {}
  chain faults {}
}
NFT
}

# sys_veth NS_A DEV_A IP_A NS_B DEV_B IP_B: a veth pair between two namespaces, each end with
# its /24 address and up, and the loopback of NS_B up.
sys_veth() {
  local ns_a="$1" dev_a="$2" ip_a="$3" ns_b="$4" dev_b="$5" ip_b="$6"
  ip link add "$dev_a" type veth peer name "$dev_b" || sys_fail "cannot create veth $dev_a"
  ip link set "$dev_a" netns "$ns_a"
  ip link set "$dev_b" netns "$ns_b"
  ip -n "$ns_a" addr add "$ip_a/24" dev "$dev_a"
  ip -n "$ns_b" addr add "$ip_b/24" dev "$dev_b"
  ip -n "$ns_b" link set lo up
  ip -n "$ns_a" link set "$dev_a" up
  ip -n "$ns_b" link set "$dev_b" up
}

# sys_add_host NAME INDEX (after sys_setup): a third host, namespace iwm-ugv-bNAME, joined to
# the workstation by a veth of its own (10.77.INDEX.0/24); it reaches the workstation's first
# address ($SYS_WS_IP, the discovery server's) through it. Sets $SYS_H3, $SYS_H3_IP and
# $SYS_VETH_H3 (its end of the link).
sys_add_host() {
  local name="$1" index="$2"
  SYS_H3="iwm-ugv-b$name"
  SYS_VETH_H3_WS="iwmx$name"
  SYS_VETH_H3="iwmy$name"
  local ws_ip="10.77.$index.1"
  SYS_H3_IP="10.77.$index.2"
  ip netns add "$SYS_H3" || sys_fail "cannot create namespace $SYS_H3"
  sys_veth "$SYS_WS" "$SYS_VETH_H3_WS" "$ws_ip" "$SYS_H3" "$SYS_VETH_H3" "$SYS_H3_IP"
  ip -n "$SYS_H3" route add "$SYS_WS_IP/32" via "$ws_ip" || sys_fail "no route from $SYS_H3 to $SYS_WS_IP"
  ip -n "$SYS_H3" route get "$SYS_WS_IP" 2>/dev/null | grep -q "dev $SYS_VETH_H3" ||
    sys_fail "no route over the veth from $SYS_H3 to $SYS_WS_IP"
}

# Drops PCT % of the packets of the link, both ways.
sys_loss() {
  ip netns exec "$SYS_UGV" nft flush chain inet iwm_link faults
  ip netns exec "$SYS_UGV" nft add rule inet iwm_link faults numgen random mod 100 "<" "$1" counter name dropped drop
}
# Drops every packet of the link (a cut) / restores it.
sys_cut() {
  ip netns exec "$SYS_UGV" nft flush chain inet iwm_link faults
  ip netns exec "$SYS_UGV" nft add rule inet iwm_link faults counter name dropped drop
}
sys_restore() { ip netns exec "$SYS_UGV" nft flush chain inet iwm_link faults; }
# Packets counted by a named counter (link_in, link_out, dropped).
sys_counter() {
  ip netns exec "$SYS_UGV" nft list counter inet iwm_link "$1" | sed -n 's/.*packets \([0-9]*\).*/\1/p'
}
sys_counter_bytes() {
  ip netns exec "$SYS_UGV" nft list counter inet iwm_link "$1" | sed -n 's/.*bytes \([0-9]*\).*/\1/p'
}

# sys_profiles UGV_SHM: the two hosts' profiles as an installer writes them (deploy/gen-profile.sh)
# with the discovery server on the workstation: $SYS_DIR/workstation.xml and $SYS_DIR/ugv.xml
# (shared memory on the workstation; on the UGV side on|off). Sets SYS_SERVER.
sys_profiles() {
  local root
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
  SYS_SERVER="$SYS_WS_IP:11811"
  "$root/deploy/gen-profile.sh" --role workstation --address "$SYS_WS_IP" \
    --discovery-server "$SYS_SERVER" --shm on --output "$SYS_DIR/workstation.xml" ||
    sys_fail "gen-profile workstation"
  "$root/deploy/gen-profile.sh" --role ugv --address "$SYS_UGV_IP" --discovery-server "$SYS_SERVER" \
    --shm "$1" --output "$SYS_DIR/ugv.xml" || sys_fail "gen-profile ugv"
}

# sys_spawn NS NAME cmd...: runs cmd in namespace NS in its own process group, log NAME.log.
sys_spawn() {
  local ns="$1" name="$2"
  shift 2
  setsid ip netns exec "$ns" "$@" >"$SYS_DIR/$name.log" 2>&1 &
  SYS_PIDS+=($!)
  eval "SYS_PID_${name//[^a-zA-Z0-9]/_}=$!"
}

# sys_wait_for FILE REGEX SECONDS [PID]: until FILE has a line matching REGEX.
sys_wait_for() {
  local file="$1" re="$2" secs="$3" pid="${4:-}"
  local deadline=$((SECONDS + secs))
  until grep -Eq -- "$re" "$file" 2>/dev/null; do
    if [ -n "$pid" ] && ! kill -0 "$pid" 2>/dev/null; then
      sys_fail "process $pid exited before '$re' appeared in $file"
    fi
    [ $SECONDS -lt $deadline ] || sys_fail "no '$re' in $file after ${secs} s"
    sleep 0.2
  done
}

# sys_applied_once DB SIM_LOG: every irrigation the scheduler's database has as applied was
# applied exactly once in the simulated world (its log), waiting up to 30 s for the world to
# hear of the last ones (a lost event is repaired by the reliable protocol, possibly after the
# scheduler ended). Sets SYS_DB_APPLIED (the command ids, sorted) or fails.
sys_applied_once() {
  local db="$1" sim_log="$2" sim_applied dups _
  SYS_DB_APPLIED="$(sqlite3 "$db" "SELECT command_id FROM irrigations WHERE status='applied' ORDER BY command_id")"
  for _ in $(seq 1 60); do
    [ "$(sed -n 's/.*irrigation_applied.*command=\([^ ]*\).*/\1/p' "$sim_log" | sort -u)" = "$SYS_DB_APPLIED" ] && break
    sleep 0.5
  done
  sim_applied="$(sed -n 's/.*irrigation_applied.*command=\([^ ]*\).*/\1/p' "$sim_log" | sort)"
  dups="$(echo "$sim_applied" | uniq -d)"
  [ -z "$dups" ] || sys_fail "irrigation applied twice in the world: $dups"
  [ "$SYS_DB_APPLIED" = "$sim_applied" ] ||
    sys_fail "irrigations in the database ($SYS_DB_APPLIED) differ from the world's ($sim_applied)"
}
