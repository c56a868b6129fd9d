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
# The services' command ledgers (state.database: auto) live under XDG_STATE_HOME: one fresh
# directory per test run, so no run is answered from an earlier run's ledger.
XDG_STATE_HOME="$(mktemp -d /tmp/iwm-test-state.XXXXXX)"
export XDG_STATE_HOME
trap 'rm -rf "$XDG_STATE_HOME"' EXIT
cd "$build"
ctest --output-on-failure --timeout 600 -j "${IWM_TEST_JOBS:-2}" "$@"
