#!/usr/bin/env bash
# Installs missing packages, builds, and runs every test (unit, integration over real Fast DDS
# on loopback, system). Extra arguments go to ctest, e.g. `deploy/test.sh -L unit`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
build="${IWM_BUILD_DIR:-$root/build}"

"$here/build.sh"
# Stale Fast DDS shared-memory files of killed processes would confuse new participants.
"$here/shm-clean.sh" || true
cd "$build"
ctest --output-on-failure --timeout 600 -j "${IWM_TEST_JOBS:-2}" "$@"
