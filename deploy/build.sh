#!/usr/bin/env bash
# Installs missing packages and builds iwm into build/ (RelWithDebInfo, ccache when present).
#   deploy/build.sh [extra cmake args...]
# Environment: IWM_BUILD_DIR (default <repo>/build), IWM_JOBS (default nproc).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
build="${IWM_BUILD_DIR:-$root/build}"
jobs="${IWM_JOBS:-$(nproc)}"

"$here/install-deps.sh"

# ccache: key on paths relative to the checkout, so clones in other folders share the cache.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@"
elif [ $# -gt 0 ]; then
  cmake -S "$root" -B "$build" "$@"
fi
start=$(date +%s)
cmake --build "$build" -j "$jobs"
echo "build: done in $(( $(date +%s) - start )) s ($build)"
