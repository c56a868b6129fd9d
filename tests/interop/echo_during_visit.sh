#!/usr/bin/env bash
# Runs as deploy/launch.sh's foreground command: starts the Cyclone DDS subscriber, waits until
# it is ready, runs the command given (the scheduler's visit), lets the last samples arrive and
# stops the subscriber. Exit status: the command's, or the subscriber's when the command passed.
#   echo_during_visit.sh ECHO_BIN OUT_JSONL [ECHO_ARGS...] -- command args...
set -uo pipefail
echo_bin="$1"; out="$2"; shift 2
echo_args=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do echo_args+=("$1"); shift; done
shift
"$echo_bin" --domain "$IWM_DOMAIN" --timeout 300 "${echo_args[@]}" >"$out" 2>"$out.err" &
echo_pid=$!
for _ in $(seq 1 100); do
  grep -q "ready" "$out.err" 2>/dev/null && break
  kill -0 "$echo_pid" 2>/dev/null || break
  sleep 0.1
done
"$@"
rc=$?
sleep 2
kill -TERM "$echo_pid" 2>/dev/null
wait "$echo_pid"
echo_rc=$?
cat "$out.err" >&2
[ "$rc" -ne 0 ] && exit "$rc"
exit "$echo_rc"
