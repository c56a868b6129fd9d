#!/usr/bin/env bash
# deploy/install-units.sh into staging roots (no systemd needed): each role gets its units,
# target, environment file, config and a generated Fast DDS profile with its addresses; the
# XML parses (that Fast DDS runs the graph with it is the two-host test's job); the example
# profiles in config/dds are the generator's output; bad input is refused; systemd-analyze
# verify (when present) accepts the units.
#   tests/system/installer_test.sh BUILD_DIR
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:?build dir}"
work="$(mktemp -d /tmp/iwm-installer-test.XXXXXX)"
trap 'rm -rf "$work"' EXIT
fails=0
check() {  # check DESCRIPTION command...
  local what="$1"
  shift
  if "$@" >/dev/null 2>&1; then echo "ok   $what"; else echo "FAIL $what"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }
lacks() { ! grep -q -- "$2" "$1"; }

ws="$work/ws"
ugv="$work/ugv"
# The workstation on an open domain (said explicitly), the UGV with DDS Security from a PKI
# made by one command.
"$src/deploy/install-units.sh" --role workstation --address 192.168.50.10 \
  --discovery-server 192.168.50.10:11811 --with-sim --domain 7 --root "$ws" --build-tree "$build" \
  --insecure || { echo "FAIL install workstation"; exit 1; }
"$src/deploy/security/make-pki.sh" --out "$work/pki" >/dev/null || { echo "FAIL make-pki"; exit 1; }
"$src/deploy/install-units.sh" --role ugv --address 192.168.50.20 --peers 192.168.50.10 \
  --domain 7 --root "$ugv" --build-tree "$build" --pki "$work/pki" || { echo "FAIL install ugv"; exit 1; }

u="$ws/etc/systemd/system"
for svc in sim camera soil_surface arm probe discovery profile; do
  check "workstation has iwm-$svc.service" test -f "$u/iwm-$svc.service"
done
for svc in ugv scheduler; do check "workstation has no iwm-$svc.service" test ! -e "$u/iwm-$svc.service"; done
check "workstation target wants its services" \
  has "$u/iwm-workstation.target" "Wants=iwm-profile.service iwm-sim.service iwm-camera.service iwm-soil_surface.service iwm-arm.service iwm-probe.service iwm-discovery.service"
check "camera restarts on failure" has "$u/iwm-camera.service" "^Restart=on-failure"
check "camera reads the environment file" has "$u/iwm-camera.service" "^EnvironmentFile=/etc/iwm/iwm.env"
check "camera runs the build tree's binary" has "$u/iwm-camera.service" "ExecStart=$build/services/camera/iwm_camera --domain \${IWM_DOMAIN}"
check "camera cleans stale shared memory first" has "$u/iwm-camera.service" "^ExecStartPre=-.*/shm-clean.sh$"
check "the cleaner the units run is installed" test -x "$ws/usr/local/lib/iwm/shm-clean.sh"
check "probe keeps its state in /var/lib/iwm" has "$u/iwm-probe.service" "^Environment=XDG_STATE_HOME=/var/lib"
check "probe may open a serial port (group dialout)" has "$u/iwm-probe.service" "^SupplementaryGroups=dialout"
check "discovery server listens on the workstation" has "$u/iwm-discovery.service" "fast-discovery-server -i 0 -l \${IWM_DISCOVERY_ADDRESS} -p \${IWM_DISCOVERY_PORT}"
e="$ws/etc/iwm/iwm.env"
check "env names the domain" has "$e" "^IWM_DOMAIN=7$"
check "env names the profile" has "$e" "^IWM_DDS_PROFILE=/etc/iwm/dds/workstation.xml$"
check "env names the config" has "$e" "^IWM_CONFIG=/etc/iwm/iwm.yaml$"
check "env names the discovery server" has "$e" "^IWM_DISCOVERY_ADDRESS=192.168.50.10$"
p="$ws/etc/iwm/dds/workstation.xml"
check "workstation profile binds its address" has "$p" "<address>192.168.50.10</address>"
check "workstation profile is a discovery client" has "$p" "<discoveryProtocol>CLIENT</discoveryProtocol>"
check "workstation profile has shared memory" has "$p" "<type>SHM</type>"
check "qos classes installed" test -f "$ws/etc/iwm/dds/qos.xml"
check "config installed" cmp "$ws/etc/iwm/iwm.yaml" "$src/config/iwm.yaml"
check "calibration installed beside it" cmp "$ws/etc/iwm/calibration.yaml" "$src/config/calibration.yaml"

u="$ugv/etc/systemd/system"
for svc in ugv scheduler profile; do check "ugv has iwm-$svc.service" test -f "$u/iwm-$svc.service"; done
for svc in camera soil_surface arm probe sim discovery; do
  check "ugv has no iwm-$svc.service" test ! -e "$u/iwm-$svc.service"
done
check "ugv target wants ugv and scheduler" has "$u/iwm-ugv.target" "Wants=iwm-profile.service iwm-ugv.service iwm-scheduler.service"
check "scheduler keeps its database in /var/lib/iwm" has "$u/iwm-scheduler.service" "--database \${IWM_DATABASE}"
check "scheduler has a state directory" has "$u/iwm-scheduler.service" "^StateDirectory=iwm"
check "ugv has iwm-dashboard.service on the scheduler's database" has "$u/iwm-dashboard.service" "--database \${IWM_DATABASE}"
check "the dashboard's token was made at install, 0600" test "$(stat -c %a "$ugv/var/lib/iwm/dashboard.token")" = 600
check "the dashboard's token is 64 hex digits" grep -Eq '^[0-9a-f]{64}$' "$ugv/var/lib/iwm/dashboard.token"
p="$ugv/etc/iwm/dds/ugv.xml"
check "ugv profile binds its address" has "$p" "<address>192.168.50.20</address>"
check "ugv profile has the workstation as initial peer" has "$p" "<locator><udpv4><address>192.168.50.10</address></udpv4></locator>"
check "ugv profile is no discovery client" lacks "$p" "CLIENT"

check "workstation env says the domain is open" has "$ws/etc/iwm/iwm.env" "^IWM_SECURITY=none$"
# The UGV's share of the PKI: its two services' identities, the CA certificates, no CA key,
# nobody else's identity; the services run on the secure profile, with the host's transports
# and the installed paths.
k="$ugv/etc/iwm/pki"
for n in iwm_ugv iwm_scheduler; do
  check "ugv has the identity of $n" test -f "$k/identities/$n.pem"
  check "the private key of $n is 0600" test "$(stat -c %a "$k/identities/$n.key")" = 600
  check "ugv has the permissions of $n" test -f "$k/permissions/$n.p7s"
done
check "ugv has no identity of the camera" test ! -e "$k/identities/iwm_camera.key"
check "no CA private key is installed" bash -c "! ls '$k/ca/' | grep -q '\.key$'"
check "the CA certificates are installed" test -f "$k/ca/identity_ca.pem" -a -f "$k/ca/permissions_ca.pem"
check "env names the secure profile" has "$ugv/etc/iwm/iwm.env" "^IWM_DDS_PROFILE=/etc/iwm/pki/secure.xml$"
check "env names the transports" has "$ugv/etc/iwm/iwm.env" "^IWM_DDS_TRANSPORT_PROFILE=/etc/iwm/dds/ugv.xml$"
check "env says DDS Security is on" has "$ugv/etc/iwm/iwm.env" "^IWM_SECURITY=pki$"
sx="$k/secure.xml"
check "secure profile for the scheduler" has "$sx" 'profile_name="iwm_participant.iwm_scheduler"'
check "secure profile for the ugv" has "$sx" 'profile_name="iwm_participant.iwm_ugv"'
check "no secure profile for the camera" lacks "$sx" 'iwm_participant.iwm_camera'
check "secure profile authenticates with PKI-DH" has "$sx" "builtin.PKI-DH"
check "secure profile points at the installed key" has "$sx" "file:///etc/iwm/pki/identities/iwm_ugv.key"
check "secure profile has no staging path" lacks "$sx" "$ugv"
check "secure profile has the host's address" has "$sx" "<address>192.168.50.20</address>"
check "secure profile has no plain participant" lacks "$sx" 'profile_name="iwm_participant"'
check "the profile unit makes the secure profile at start" has "$u/iwm-profile.service" "make-pki.sh --profiles-only --out /etc/iwm/pki"
check "make-pki.sh is installed for it" test -x "$ugv/usr/local/lib/iwm/make-pki.sh"

# Every generated profile is well-formed XML.
for x in "$ws/etc/iwm/dds/workstation.xml" "$ugv/etc/iwm/dds/ugv.xml" "$ugv/etc/iwm/pki/secure.xml"; do
  check "$(basename "$x") parses" python3 -c "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])" "$x"
done

# The shipped example profiles are what the generator makes (regenerate, never hand-edit).
for ex in "workstation --address 192.168.50.10 --peers 192.168.50.20" \
          "ugv --address 192.168.50.20 --peers 192.168.50.10" \
          "workstation --address 192.168.50.10 --discovery-server 192.168.50.10:11811" \
          "ugv --address 192.168.50.20 --discovery-server 192.168.50.10:11811"; do
  set -- $ex
  name="$1"
  case "$ex" in *discovery*) name="$1-discovery" ;; esac
  # shellcheck disable=SC2086
  "$src/deploy/gen-profile.sh" --role $ex --output "$work/$name.xml"
  check "config/dds/$name.xml is the generator's output" cmp "$work/$name.xml" "$src/config/dds/$name.xml"
done

# The profile service regenerates the profile from the env file alone (an address change).
sed -i 's/^IWM_HOST_ADDRESS=.*/IWM_HOST_ADDRESS=192.168.60.20/' "$ugv/etc/iwm/iwm.env"
(set -a; . "$ugv/etc/iwm/iwm.env"; set +a
 "$ugv/usr/local/lib/iwm/gen-profile.sh" --output "$work/regen.xml")
check "profile regenerated from iwm.env" has "$work/regen.xml" "<address>192.168.60.20</address>"
"$ugv/usr/local/lib/iwm/make-pki.sh" --profiles-only --out "$k" --transport-profile "$work/regen.xml" >/dev/null
check "secure profile regenerated with the new address" has "$sx" "<address>192.168.60.20</address>"
# A re-install keeps the host's env file.
"$src/deploy/install-units.sh" --role ugv --address 192.168.50.20 --peers 192.168.50.10 \
  --root "$ugv" --build-tree "$build" --pki "$work/pki" >/dev/null
check "re-install keeps iwm.env" has "$ugv/etc/iwm/iwm.env" "^IWM_HOST_ADDRESS=192.168.60.20$"

# Bad input is refused with a reason and installs nothing.
check "bad address refused" bash -c "! '$src/deploy/install-units.sh' --role ugv --address 10.0.0.300 --peers 10.0.0.1 --insecure --root '$work/bad' 2>'$work/bad.err' && grep -q 'not an IPv4' '$work/bad.err' && test ! -e '$work/bad/etc'"
check "neither --pki nor --insecure refused" bash -c "! '$src/deploy/install-units.sh' --role ugv --address 10.0.0.3 --peers 10.0.0.1 --root '$work/bad3' 2>'$work/bad3.err' && grep -q 'DDS Security' '$work/bad3.err' && test ! -e '$work/bad3/etc'"
"$src/deploy/security/make-pki.sh" --out "$work/pki-ugv-only" --only iwm_ugv >/dev/null
check "a PKI without the scheduler's identity refused" bash -c "! '$src/deploy/install-units.sh' --role ugv --address 10.0.0.3 --peers 10.0.0.1 --pki '$work/pki-ugv-only' --root '$work/bad4' 2>'$work/bad4.err' && grep -q 'iwm_scheduler' '$work/bad4.err' && test ! -e '$work/bad4/etc'"
check "bad role refused" bash -c "! '$src/deploy/install-units.sh' --role tractor --address 10.0.0.3 --root '$work/bad2'"
check "peers or server required" bash -c "! '$src/deploy/gen-profile.sh' --role ugv --address 10.0.0.3"

# systemd's own checker on the staged units (executables resolved inside the staging root).
if command -v systemd-analyze >/dev/null; then
  for r in "$ws" "$ugv"; do
    v="$work/verify-$(basename "$r")"
    mkdir -p "$v"
    for f in "$r"/etc/systemd/system/iwm-*; do
      sed "s|/usr/local/lib/iwm|$r/usr/local/lib/iwm|g" "$f" >"$v/$(basename "$f")"
    done
    if (cd "$v" && systemd-analyze verify iwm-* >"$v.log" 2>&1) && ! grep -q . "$v.log"; then
      echo "ok   systemd-analyze verify ($(basename "$r"))"
    else
      echo "FAIL systemd-analyze verify ($(basename "$r")):"; cat "$v.log"; fails=$((fails + 1))
    fi
  done
else
  echo "note: systemd-analyze not found, units checked by content only"
fi

[ $fails -eq 0 ] || { echo "$fails check(s) failed"; exit 1; }
echo "all installer checks passed"
