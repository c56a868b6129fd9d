#!/usr/bin/env bash
# deploy/shm-clean.sh on a scratch directory: a stale data-sharing pool is removed; one that a
# live process maps, one younger than --min-age, and files that are not data-sharing pools are
# kept.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
clean="$here/../../deploy/shm-clean.sh"
dir="$(mktemp -d)"
holder=""
cleanup() { [ -n "$holder" ] && kill "$holder" 2>/dev/null; rm -rf "$dir"; }
trap cleanup EXIT
fail() { echo "shm_clean_test: FAIL: $*" >&2; exit 1; }

head -c 4096 /dev/zero >"$dir/fast_datasharing_stale"
head -c 4096 /dev/zero >"$dir/fast_datasharing_mapped"
head -c 4096 /dev/zero >"$dir/fastrtps_0123456789abcdef"
# A live process that maps one pool, as a writer or reader does.
python3 -c '
import mmap, sys, time
f = open(sys.argv[1], "r+b")
m = mmap.mmap(f.fileno(), 0)
print("mapped", flush=True)
time.sleep(60)
' "$dir/fast_datasharing_mapped" >"$dir/holder.out" &
holder=$!
for _ in $(seq 50); do grep -q mapped "$dir/holder.out" 2>/dev/null && break; sleep 0.1; done
grep -q mapped "$dir/holder.out" || fail "the mapping process did not start"

# Young files are kept whatever maps them.
"$clean" --dir "$dir" --min-age 3600 >/dev/null
[ -f "$dir/fast_datasharing_stale" ] || fail "removed a pool younger than --min-age"

out="$("$clean" --dir "$dir" --min-age 0 --dry-run)"
grep -q "would remove $dir/fast_datasharing_stale" <<<"$out" || fail "dry run did not name the stale pool: $out"
[ -f "$dir/fast_datasharing_stale" ] || fail "dry run removed a file"

out="$("$clean" --dir "$dir" --min-age 0)"
[ ! -e "$dir/fast_datasharing_stale" ] || fail "the stale pool is still there"
[ -f "$dir/fast_datasharing_mapped" ] || fail "removed a pool a live process maps"
[ -f "$dir/fastrtps_0123456789abcdef" ] || fail "removed a file that is not a data-sharing pool"
grep -q "removed 1 stale data-sharing pool" <<<"$out" || fail "unexpected report: $out"

if "$clean" --min-age soon >/dev/null 2>&1; then fail "accepted --min-age soon"; fi
echo "shm_clean_test: ok"
