#!/usr/bin/env bash
# Runs one libFuzzer harness for a bounded time on a copy of its committed seed corpus, so the
# inputs it discovers never land in the source tree. A crash, a sanitizer report, a leak or a
# timeout fails the test; the input is kept as WORK/crash-* (libFuzzer prints its path).
#   run_fuzzer.sh HARNESS SEED_DIR WORK_DIR SECONDS [extra seed generator]
set -euo pipefail
harness="$1"; seeds="$2"; work="$3"; seconds="$4"; generator="${5:-}"
[ -x "$harness" ] || { echo "run_fuzzer: $harness is missing (fuzz.build failed?)" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work/corpus"
cp "$seeds"/* "$work/corpus/"
# Inputs that once crashed this harness (tests/fuzz/crashes/<harness>_*) run first, every time.
name="$(basename "$seeds")"
for f in "$(dirname "$(dirname "$seeds")")/crashes/${name}"_*; do
  [ -f "$f" ] && cp "$f" "$work/corpus/"
done
[ -n "$generator" ] && "$generator" "$work/corpus"
cd "$work"
# -rss_limit_mb: a sample that makes the code allocate gigabytes is a finding too. PCL's readers
# complain on stderr about every malformed file; those lines are dropped from the log.
set +e
# A fixed seed (IWM_FUZZ_SEED, default 1) keeps CI reproducible; IWM_FUZZ_SEED=0 explores
# with a random one.
"$harness" -seed="${IWM_FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/" "$work/corpus" 2>&1 | grep -av '^\[pcl::'
rc=${PIPESTATUS[0]}
ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* 2>/dev/null && rc=1
exit "$rc"
