#!/usr/bin/env bash
# Run inside deploy/launch.sh (the graph is up): the scheduler is killed with SIGKILL twice in
# the middle of visits and restarted on the same database each time.
#   1st run: killed once visit 1's container is at the workstation (after the fetch).
#   2nd run: resumes visit 1, finishes it (decision #1), starts visit 2, killed right after its
#            decision (#2).
#   3rd run: resumes visit 2 (re-sends an unconfirmed irrigation with its own id, or returns).
# Usage: restart_scenario.sh SCHEDULER_BIN CONFIG DATABASE OUT_DIR
set -uo pipefail
sched="$1" config="$2" db="$3" out="$4"
args=(--domain "$IWM_DOMAIN" --config "$config" --database "$db" --wait-for-graph 60)

# Runs the scheduler until its output has the N-th line matching PATTERN, then SIGKILLs it.
run_and_kill() {
  local log="$1" pattern="$2" nth="$3" visits="$4"
  "$sched" "${args[@]}" --visits "$visits" >"$log" 2>&1 &
  local pid=$! deadline=$((SECONDS + 150))
  while [ "$(grep -c -- "$pattern" "$log")" -lt "$nth" ]; do
    if ! kill -0 "$pid" 2>/dev/null; then
      echo "scenario: the scheduler ended before '$pattern' #$nth:"; cat "$log"; return 1
    fi
    if [ $SECONDS -ge $deadline ]; then
      echo "scenario: no '$pattern' #$nth within 150 s:"; cat "$log"; kill -KILL "$pid"; return 1
    fi
    sleep 0.05
  done
  kill -KILL "$pid"
  wait "$pid" 2>/dev/null
  echo "scenario: scheduler killed (SIGKILL) after '$pattern' #$nth"
  # What systemd does before it starts the unit again (deploy/systemd: RestartSec=2,
  # ExecStartPre=fastdds shm clean): Fast DDS 2.9.1 does not always reconnect a participant
  # that starts at once on the killed one's shared-memory port (seen once in CI: the restarted
  # scheduler matched nothing for 60 s).
  command -v fastdds >/dev/null && fastdds shm clean >/dev/null 2>&1
  sleep 2
}

run_and_kill "$out/run1.out" "is at the workstation" 1 2 || exit 1
run_and_kill "$out/run2.out" "decision: " 2 2 || exit 1
"$sched" "${args[@]}" --visits 1 >"$out/run3.out" 2>&1
rc=$?
echo "scenario: third run exited $rc"
exit $rc
