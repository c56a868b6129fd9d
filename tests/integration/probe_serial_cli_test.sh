#!/usr/bin/env bash
# The probe's serial backend end to end with a pseudo-terminal made by socat (a microcontroller
# on a USB port, as the integrator wires it): `iwm_probe read` against a peer that streams the
# recorded session's valid lines, then a service start without the device. Usage:
#   probe_serial_cli_test.sh IWM_PROBE SESSION_FILE
set -euo pipefail
probe=$1
session=$2
command -v socat >/dev/null || { echo "SKIP: socat not installed"; exit 77; }
dir=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

cat >"$dir/iwm.yaml" <<YAML
probe:
  calibration_file: ""
  backend: serial
  serial:
    device: $dir/ttyPROBE
    baud: 115200
    connect_timeout_s: 2.0
    sample_timeout_s: 0.3
  state:
    database: ":memory:"
YAML

# The port (ttyPROBE) and the firmware's side (fw), both raw.
socat "pty,raw,echo=0,link=$dir/ttyPROBE" "pty,raw,echo=0,link=$dir/fw" 2>"$dir/socat.log" &
pids+=($!)
for _ in $(seq 50); do [ -e "$dir/fw" ] && [ -e "$dir/ttyPROBE" ] && break; sleep 0.1; done
[ -e "$dir/fw" ] || fail "socat made no pty: $(cat "$dir/socat.log")"

# The firmware: the session's sample lines (its corrupted ones too) in a loop at 100 lines/s,
# after a banner.
(
  exec >"$dir/fw"
  printf '# iwm-probe firmware 1.0 adc_bits=12 rate_hz=100\r\n'
  while true; do
    grep '^\$P' "$session" | while IFS= read -r line; do printf '%s\r\n' "$line"; sleep 0.01; done
  done
) 2>/dev/null &
pids+=($!)

out=$("$probe" --config "$dir/iwm.yaml" read --count 3 --window 0.2 --json 2>"$dir/read.err") ||
  fail "read exited $?: $(cat "$dir/read.err")"
echo "$out"
cat "$dir/read.err"
[ "$(echo "$out" | grep -c '"quality":"ok"')" = 3 ] || fail "expected 3 ok readings"
echo "$out" | grep -q '"samples":10' || fail "expected 10 samples per reading"
echo "$out" | grep -q '"temperature_measured":true' || fail "the thermistor field was not used"
grep -q '30 samples' "$dir/read.err" || fail "the link's counters do not say 30 samples"

# The device unplugged: the firmware and the pty go away. A reading cannot start (exit 3), the
# service refuses to start (exit 1), each with the reason.
for p in "${pids[@]}"; do pkill -P "$p" 2>/dev/null || true; kill "$p" 2>/dev/null || true; done
wait 2>/dev/null || true
pids=()
set +e
"$probe" --config "$dir/iwm.yaml" read --count 1 --window 0.2 2>"$dir/absent.err"
rc=$?
set -e
cat "$dir/absent.err"
[ $rc = 3 ] || fail "read without the device exited $rc, expected 3"
grep -q "cannot open $dir/ttyPROBE" "$dir/absent.err" || fail "no reason given"
set +e
timeout 20 "$probe" --config "$dir/iwm.yaml" --domain 199 >"$dir/service.log" 2>&1
rc=$?
set -e
cat "$dir/service.log"
[ $rc = 1 ] || fail "the service without its device exited $rc, expected 1"
grep -q "'serial' cannot start" "$dir/service.log" || fail "the service did not say why"
echo "PASS"
