#!/usr/bin/env bash
# Run inside deploy/launch.sh (the graph is up) in a mount namespace of its own (unshare -m):
# the scheduler's database lives on a small file system of its own (tmpfs), which is filled up
# once visit 1's container is at the workstation, left full for 10 s, then freed. (A file
# system remounted read-only refuses writes alike; a bind mount cannot be made read-only while
# SQLite holds the file open for writing, so the test fills the disk.) At the end the database
# is copied to OUT_DIR/db for the test to read.
# Usage: disk_full_scenario.sh SCHEDULER_BIN CONFIG DATABASE_DIR OUT_DIR
set -uo pipefail
sched="$1" config="$2" dbdir="$3" out="$4"
log="$out/run.out"
mount -t tmpfs -o size=64m iwm-test-db "$dbdir" || { echo "scenario: cannot mount a tmpfs on $dbdir (needs root)"; exit 2; }
"$sched" --domain "$IWM_DOMAIN" --config "$config" --database "$dbdir/iwm.db" \
    --wait-for-graph 60 --visits 2 >"$log" 2>&1 &
pid=$!

# Waits until the log has a line matching PATTERN (fixed string), or fails after S seconds.
wait_for() {
  local pattern="$1" s="$2" deadline=$((SECONDS + $2))
  while ! grep -qF -- "$pattern" "$log"; do
    if ! kill -0 "$pid" 2>/dev/null; then
      echo "scenario: the scheduler ended before '$pattern':"; cat "$log"; return 1
    fi
    if [ $SECONDS -ge $deadline ]; then
      echo "scenario: no '$pattern' within $s s:"; cat "$log"; kill -KILL "$pid"; return 1
    fi
    sleep 0.05
  done
}

wait_for "is at the workstation" 150 || exit 1
dd if=/dev/zero of="$dbdir/filler" bs=64k 2>/dev/null
echo "scenario: database file system full ($(df --output=avail -k "$dbdir" | tail -1 | tr -d ' ') kB free)"
wait_for "the database refuses writes" 60 || { rm -f "$dbdir/filler"; exit 1; }
held_from=$(wc -l <"$log")
sleep 10
held_to=$(wc -l <"$log")
# Visit steps the scheduler reported while the database refused writes (none may advance).
steps=$(sed -n "$((held_from + 1)),${held_to}p" "$log" | grep -c '^\[v')
echo "scenario: visit steps while full: $steps"
rm -f "$dbdir/filler"
echo "scenario: database file system freed"
wait_for "the database takes writes again" 30 || exit 1
wait "$pid"
rc=$?
echo "scenario: scheduler exited $rc"
mkdir -p "$out/db" && cp "$dbdir"/iwm.db* "$out/db/"
exit $rc
