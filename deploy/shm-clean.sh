#!/usr/bin/env bash
# Removes the Fast DDS shared-memory files that processes killed outright left in /dev/shm,
# and only those: run before a service starts (systemd ExecStartPre, deploy/launch.sh).
#
#   fastrtps_*           shared-memory transport segments and ports: `fastdds shm clean`
#                        removes those no live process holds (it checks their locks)
#   fast_datasharing_*   data-sharing pools of the camera streams (docs/architecture.md,
#                        "Stream"; 15-90 MB mapped each): `fastdds shm clean` of Fast DDS 2.9.1
#                        does not know them. Removed here when no process maps them (none of
#                        /proc/*/maps names them) and they are older than --min-age seconds, so
#                        a pool being created right now is never touched.
#
#   deploy/shm-clean.sh [--dir /dev/shm] [--min-age 30] [--dry-run]
# Prints what it removed; exit 0 also when there was nothing to do.
set -euo pipefail
dir=/dev/shm
min_age=30
dry=0
while [ $# -gt 0 ]; do
  case "$1" in
    --dir) dir="$2"; shift 2 ;;
    --min-age) min_age="$2"; shift 2 ;;
    --dry-run) dry=1; shift ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "shm-clean: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$min_age" =~ ^[0-9]+$ ]] || { echo "shm-clean: --min-age must be whole seconds" >&2; exit 2; }

if [ "$dir" = /dev/shm ] && command -v fastdds >/dev/null; then
  [ "$dry" = 1 ] || fastdds shm clean >/dev/null 2>&1 || true
fi

shopt -s nullglob
pools=("$dir"/fast_datasharing_*)
[ ${#pools[@]} -gt 0 ] || exit 0
# Every file some process maps right now (the writer that owns a pool and its readers).
mapped="$(cat /proc/[0-9]*/maps 2>/dev/null | awk '{print $6}' | grep '/fast_datasharing_' | sort -u || true)"
now="$(date +%s)"
removed=0
for f in "${pools[@]}"; do
  if grep -qxF "$f" <<<"$mapped"; then continue; fi
  changed="$(stat -c %Z "$f" 2>/dev/null || echo "$now")"
  [ $((now - changed)) -ge "$min_age" ] || continue
  if [ "$dry" = 1 ]; then
    echo "shm-clean: would remove $f"
  else
    rm -f -- "$f" && removed=$((removed + 1))
  fi
done
[ "$removed" -eq 0 ] || echo "shm-clean: removed $removed stale data-sharing pool(s) from $dir"
