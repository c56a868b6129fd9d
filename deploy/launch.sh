#!/usr/bin/env bash
# Starts the iwm graph on this machine, one process per service, waits until every service
# says it is ready, runs an optional foreground command (typically the scheduler), then stops
# everything cleanly: SIGTERM, a grace period, SIGKILL for stragglers, and removal of Fast DDS
# shared-memory files the services left. Nothing stays running after this script.
#
#   deploy/launch.sh [options] [-- command args...]
#
# Options:
#   --domain N        DDS domain (default $IWM_DOMAIN or 0)
#   --config FILE     iwm config (default config/iwm.yaml)
#   --profile FILE    Fast DDS profile (default config/dds/loopback.xml: loopback only)
#   --log-dir DIR     one log per service (default a new temp dir)
#   --state-dir DIR   the services' persistent state, e.g. the probe's executed requests
#                     (XDG_STATE_HOME; default LOG_DIR/state: each run starts clean, as its
#                     scheduler database usually does; give the same DIR to continue one)
#   --services LIST   space-separated services to start (default: sim ugv camera soil_surface arm probe)
#   --bin-dir DIR     where the iwm_* executables are (default build/services/*)
#   --ready-timeout S seconds to wait for every service's "ready" (default 60)
#   --restarts N      times a service that asks for a restart is started again (default 5;
#                     0: never). A service exits with status 75 when its health watchdog finds
#                     a DDS pair that never matches (the Fast DDS 2.9.1 fault under DDS
#                     Security): it is started again after 2 s on a fresh participant, as the
#                     systemd units do (Restart=on-failure, RestartSec=2). Its log continues.
# The command runs with IWM_DOMAIN, IWM_CONFIG, IWM_DDS_PROFILE and IWM_LOG_DIR set; its exit
# status is this script's. Without a command the graph runs until SIGINT/SIGTERM, and stops
# when a service exits other than for a restart; with one, such an exit is reported and the
# command goes on (it sees the service missing).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"

domain="${IWM_DOMAIN:-0}"
config="$root/config/iwm.yaml"
profile="$root/config/dds/loopback.xml"
log_dir=""
state_dir=""
services="sim ugv camera soil_surface arm probe"
bin_dir=""
ready_timeout=60
restart_limit=5

usage() { sed -n '2,28p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --profile) profile="$2"; shift 2 ;;
    --log-dir) log_dir="$2"; shift 2 ;;
    --state-dir) state_dir="$2"; shift 2 ;;
    --services) services="$2"; shift 2 ;;
    --bin-dir) bin_dir="$2"; shift 2 ;;
    --ready-timeout) ready_timeout="$2"; shift 2 ;;
    --restarts) restart_limit="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "launch: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done

case "$restart_limit" in ''|*[!0-9]*) echo "launch: --restarts '$restart_limit' is not a count" >&2; exit 2 ;; esac
[ -f "$config" ] || { echo "launch: config '$config' not found" >&2; exit 2; }
[ -f "$profile" ] || { echo "launch: DDS profile '$profile' not found" >&2; exit 2; }
[ -n "$log_dir" ] || log_dir="$(mktemp -d /tmp/iwm-logs.XXXXXX)"
mkdir -p "$log_dir"
# Request ids are unique within one scheduler database, not across databases: a probe that
# remembered another run's ids would replay that run's readings. One state per run.
[ -n "$state_dir" ] || state_dir="$log_dir/state"
mkdir -p "$state_dir"
export XDG_STATE_HOME="$state_dir"

find_bin() {
  local name="iwm_$1"
  if [ -n "$bin_dir" ]; then echo "$bin_dir/$name"; return; fi
  local build="${IWM_BUILD_DIR:-$root/build}"
  echo "$build/services/$1/$name"
}

declare -A pids=()
declare -A restarts=()
declare -A reported=()
command_pid=""
stopping=0
stop_all() {
  [ "$stopping" = 1 ] && return
  stopping=1
  local name pid
  for name in "${!pids[@]}"; do
    [ -n "${reported[$name]:-}" ] && unset "pids[$name]"  # exited, reported already
  done
  for name in "${!pids[@]}"; do
    pid="${pids[$name]}"
    kill -TERM "$pid" 2>/dev/null || true
  done
  local deadline=$((SECONDS + 10))
  for name in "${!pids[@]}"; do
    pid="${pids[$name]}"
    while kill -0 "$pid" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "launch: $name (pid $pid) ignored SIGTERM for 10 s: killing it" >&2
      kill -KILL "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null
    local rc=$?
    # 143 = terminated by our SIGTERM without a handler; services exit 0 on SIGTERM.
    if [ $rc -ne 0 ] && [ $rc -ne 143 ]; then
      echo "launch: $name exited with status $rc (log: $log_dir/$name.log)" >&2
    fi
  done
  # Segments of processes that are gone (a killed service leaves its own behind).
  "$root/deploy/shm-clean.sh" >/dev/null 2>&1 || true
}
# The foreground command runs in the background of this script (so that the services are
# supervised meanwhile): a signal to this script is passed on to it.
stop_command() {
  [ -n "$command_pid" ] || return 0
  kill -TERM "$command_pid" 2>/dev/null || true
  wait "$command_pid" 2>/dev/null
  command_pid=""
}
trap 'stop_command; stop_all' EXIT
trap 'stop_command; stop_all; exit 130' INT
trap 'stop_command; stop_all; exit 143' TERM

export IWM_DOMAIN="$domain" IWM_CONFIG="$config" IWM_DDS_PROFILE="$profile" IWM_LOG_DIR="$log_dir"
export IWM_CONFIG_DIR="${IWM_CONFIG_DIR:-$root/config}"

echo "launch: domain $domain, config $config, logs in $log_dir"
# Shared-memory files left by processes killed outright earlier (deploy/shm-clean.sh removes
# only those no live process holds, so graphs running beside this one keep theirs).
"$root/deploy/shm-clean.sh" >/dev/null 2>&1 || true
start_service() {  # (re)starts a service; its log continues across restarts
  "$(find_bin "$1")" --domain "$domain" --config "$config" --profile "$profile" \
    >>"$log_dir/$1.log" 2>&1 &
  pids[$1]=$!
}
for svc in $services; do
  bin="$(find_bin "$svc")"
  [ -x "$bin" ] || { echo "launch: $bin is missing: build first (deploy/build.sh)" >&2; exit 2; }
  : >"$log_dir/$svc.log"  # a new log per run
  start_service "$svc"
done

# One pass over the services: one that asked for a restart (exit 75) is started again, up to
# --restarts times; false when another has exited (reported once).
supervise() {
  local svc rc gone=0
  for svc in $services; do
    [ -n "${reported[$svc]:-}" ] && { gone=1; continue; }
    kill -0 "${pids[$svc]}" 2>/dev/null && continue
    wait "${pids[$svc]}" 2>/dev/null
    rc=$?
    local n="${restarts[$svc]:-0}"
    if [ "$rc" -eq 75 ] && [ "$n" -lt "$restart_limit" ]; then
      restarts[$svc]=$((n + 1))
      echo "launch: $svc asked for a restart (status 75: a DDS pair that never matched); starting it again in 2 s ($((n + 1)) of $restart_limit)" >&2
      sleep 2
      start_service "$svc"
      continue
    fi
    echo "launch: $svc exited with status $rc$([ "$rc" -eq 75 ] && echo ", restarted $n times already"); log: $log_dir/$svc.log" >&2
    reported[$svc]=1
    gone=1
  done
  return $gone
}

# Ready when each log has its "ready" line; a service that died is reported with its log.
deadline=$((SECONDS + ready_timeout))
for svc in $services; do
  while ! grep -q " ready " "$log_dir/$svc.log" 2>/dev/null; do
    if ! kill -0 "${pids[$svc]}" 2>/dev/null; then
      echo "launch: $svc died during start-up; its log:" >&2
      tail -n 20 "$log_dir/$svc.log" >&2
      exit 1
    fi
    if [ $SECONDS -ge $deadline ]; then
      echo "launch: $svc not ready after ${ready_timeout} s; its log:" >&2
      tail -n 20 "$log_dir/$svc.log" >&2
      exit 1
    fi
    sleep 0.1
  done
  echo "launch: $svc ready (pid ${pids[$svc]})"
done

if [ $# -gt 0 ]; then
  "$@" <&0 &  # the script's stdin, not /dev/null, as a foreground command had
  command_pid=$!
  while kill -0 "$command_pid" 2>/dev/null; do
    supervise || true
    sleep 0.5
  done
  wait "$command_pid"
  rc=$?
  command_pid=""
  exit $rc
fi
echo "launch: graph running; Ctrl-C stops it"
while true; do
  if ! supervise; then
    echo "launch: stopping the graph" >&2
    exit 1
  fi
  sleep 1
done
