#!/usr/bin/env bash
# Creates everything the iwm graph needs to run with DDS Security (docs/security.md):
#
#   OUT/ca/identity_ca.{key,pem}        identity CA (signs participant certificates)
#   OUT/ca/permissions_ca.{key,pem}     permissions CA (signs governance and permissions)
#   OUT/identities/NAME.{key,pem}       one EC P-256 key + certificate per participant
#   OUT/governance.xml, governance.p7s  domain rules (S/MIME signed by the permissions CA)
#   OUT/permissions/NAME.{xml,p7s}      what NAME may publish/subscribe (signed)
#   OUT/secure.xml                      Fast DDS profiles "iwm_participant.NAME" enabling
#                                       PKI-DH, Access-Permissions and AES-GCM-GMAC
#
#   deploy/security/make-pki.sh --out DIR [options]
#
# Options:
#   --out DIR            where to write (required; created; existing CA keys are reused)
#   --days N             certificate and permission validity in days (default 365)
#   --tool NAME:SUB:PUB  an extra participant (a monitoring tool, a test intruder); SUB and PUB
#                        are comma-separated topic patterns (fnmatch, e.g. "iwm/soil/*"), either
#                        may be empty. Repeatable.
#   --only NAMES         issue only these participants (comma-separated), e.g. a test's
#                        second, untrusted PKI
#   --renew NAMES        re-issue the certificates and permissions of these participants
#                        (comma-separated, or "all") with the existing CAs: rotation
#   --profiles-only      only rewrite OUT/secure.xml for the identities present in OUT
#   --transport-profile FILE   Fast DDS profile with the transports to copy into every secure
#                        profile (default config/dds/loopback.xml)
# Private keys are written 0600; nothing here is meant to be committed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"

out=""
days=365
profiles_only=0
renew=""
only=""
transport_profile="$root/config/dds/loopback.xml"
declare -a tools=()

usage() { sed -n '2,30p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --tool) tools+=("$2"); shift 2 ;;
    --renew) renew="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --profiles-only) profiles_only=1; shift ;;
    --transport-profile) transport_profile="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "make-pki: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "make-pki: --out DIR is required" >&2; exit 2; }
[[ "$days" =~ ^[0-9]+$ ]] && [ "$days" -ge 1 ] || { echo "make-pki: --days must be >= 1" >&2; exit 2; }
[ -f "$transport_profile" ] || { echo "make-pki: '$transport_profile' not found" >&2; exit 2; }
command -v openssl >/dev/null || { echo "make-pki: openssl is missing" >&2; exit 2; }
mkdir -p "$out/ca" "$out/identities" "$out/permissions"
out="$(cd "$out" && pwd)"
umask 077

# Topics each service publishes and subscribes (services/common/include/iwm/dds/topics.hpp and
# the table in docs/architecture.md). Every service may follow the simulated clock.
declare -A pub sub
pub[iwm_sim]="iwm/sim/clock iwm/sim/truth iwm/greenhouse/climate iwm/greenhouse/climate_forecast iwm/irrigation/drainage"
sub[iwm_sim]="iwm/ugv/status iwm/irrigation/event"
pub[iwm_ugv]="iwm/ugv/status iwm/irrigation/event"
sub[iwm_ugv]="iwm/ugv/mission iwm/irrigation/command iwm/sim/clock"
pub[iwm_camera]="iwm/camera/info iwm/camera/points iwm/camera/image iwm/arm/view_request"
sub[iwm_camera]="iwm/camera/capture_request iwm/arm/state iwm/arm/view_result iwm/sim/truth iwm/sim/clock"
pub[iwm_soil_surface]="iwm/soil/surface iwm/soil/canopy iwm/soil/occupancy_map"
sub[iwm_soil_surface]="iwm/camera/capture_request iwm/camera/info iwm/camera/points iwm/camera/image iwm/sim/clock"
pub[iwm_arm]="iwm/arm/state iwm/arm/sample_feedback iwm/arm/sample_result iwm/arm/view_result"
sub[iwm_arm]="iwm/arm/sample_request iwm/arm/view_request iwm/sim/truth iwm/sim/clock"
pub[iwm_probe]="iwm/soil/probe_reading"
sub[iwm_probe]="iwm/probe/request iwm/sim/truth iwm/sim/clock"
pub[iwm_scheduler]="iwm/ugv/mission iwm/camera/capture_request iwm/arm/sample_request iwm/probe/request iwm/irrigation/command iwm/soil/assessment iwm/greenhouse/container_status iwm/greenhouse/plan iwm/operator/event"
sub[iwm_scheduler]="iwm/ugv/status iwm/soil/surface iwm/soil/canopy iwm/arm/sample_feedback iwm/arm/sample_result iwm/soil/probe_reading iwm/irrigation/event iwm/irrigation/drainage iwm/sim/clock iwm/greenhouse/climate iwm/greenhouse/climate_forecast iwm/operator/command"
# The dashboard: everything a grower sees, and operators' commands to the scheduler.
pub[iwm_dashboard]="iwm/operator/command"
sub[iwm_dashboard]="iwm/soil/* iwm/greenhouse/* iwm/ugv/status iwm/irrigation/event iwm/operator/event iwm/health iwm/sim/truth"
# A read-only monitor (dashboards, the tests' observer): soil data, status and outcomes.
pub[iwm_monitor]=""
sub[iwm_monitor]="iwm/soil/* iwm/greenhouse/* iwm/ugv/status iwm/arm/sample_result iwm/irrigation/event iwm/health"
names="iwm_sim iwm_ugv iwm_camera iwm_soil_surface iwm_arm iwm_probe iwm_scheduler iwm_dashboard iwm_monitor"
# Every service says how it is (iwm/health, docs/architecture.md "Health and watchdog").
for n in iwm_sim iwm_ugv iwm_camera iwm_soil_surface iwm_arm iwm_probe iwm_scheduler iwm_dashboard; do
  pub[$n]="${pub[$n]} iwm/health"
done
for t in "${tools[@]}"; do
  IFS=: read -r tname tsub tpub <<<"$t"
  [[ "$tname" =~ ^[A-Za-z0-9_]+$ ]] || { echo "make-pki: bad tool name in '$t'" >&2; exit 2; }
  sub[$tname]="${tsub//,/ }"
  pub[$tname]="${tpub//,/ }"
  names="$names $tname"
done

subject_of() { echo "/O=iwm/OU=greenhouse/CN=$1"; }
# The same name as Fast DDS prints it (RFC 2253, most specific first).
rfc2253_of() { echo "CN=$1,OU=greenhouse,O=iwm"; }

make_ca() {  # name file-stem
  local stem="$out/ca/$2"
  [ -f "$stem.key" ] && [ -f "$stem.pem" ] && return 0
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$stem.key" 2>/dev/null
  openssl req -new -x509 -sha256 -key "$stem.key" -days $((days * 3)) -out "$stem.pem" \
    -subj "/O=iwm/OU=greenhouse/CN=$1" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
  chmod 0644 "$stem.pem"
  echo "make-pki: created $1 ($stem.pem)"
}

sign_smime() {  # in out
  openssl smime -sign -in "$1" -text -out "$2" -signer "$out/ca/permissions_ca.pem" \
    -inkey "$out/ca/permissions_ca.key"
  chmod 0644 "$2"
}

needs_renewal() {  # name
  [ "$renew" = all ] && return 0
  [[ ",$renew," == *",$1,"* ]]
}

make_identity() {  # name
  local stem="$out/identities/$1"
  if [ -f "$stem.pem" ] && ! needs_renewal "$1"; then return 0; fi
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$stem.key" 2>/dev/null
  openssl req -new -sha256 -key "$stem.key" -subj "$(subject_of "$1")" -out "$stem.csr"
  printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' \
    >"$stem.ext"
  openssl x509 -req -sha256 -in "$stem.csr" -CA "$out/ca/identity_ca.pem" \
    -CAkey "$out/ca/identity_ca.key" -CAcreateserial -CAserial "$out/ca/identity_ca.srl" \
    -days "$days" -extfile "$stem.ext" -out "$stem.pem" 2>/dev/null
  rm -f "$stem.csr" "$stem.ext"
  chmod 0644 "$stem.pem"
}

topics_xml() {  # space-separated topics; wildcards (iwm/soil/*, *) stay DDS patterns
  local t
  local -a list
  read -ra list <<<"$1"  # word splitting without pathname expansion
  for t in "${list[@]}"; do printf '            <topic>%s</topic>\n' "$t"; done
}

make_permissions() {  # name
  local xml="$out/permissions/$1.xml"
  if [ -f "$out/permissions/$1.p7s" ] && ! needs_renewal "$1"; then return 0; fi
  local not_before not_after
  not_before="$(date -u -d '-1 hour' +%Y-%m-%dT%H:%M:%S)"
  not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"
  {
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'
    echo '     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
    echo '  <permissions>'
    echo "    <grant name=\"$1\">"
    echo "      <subject_name>$(rfc2253_of "$1")</subject_name>"
    echo "      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>"
    if [ -n "${pub[$1]}${sub[$1]}" ]; then
      echo '      <allow_rule>'
      echo '        <domains><id_range><min>0</min><max>232</max></id_range></domains>'
      if [ -n "${pub[$1]}" ]; then
        echo '        <publish>'
        echo '          <topics>'
        topics_xml "${pub[$1]}"
        echo '          </topics>'
        echo '        </publish>'
      fi
      if [ -n "${sub[$1]}" ]; then
        echo '        <subscribe>'
        echo '          <topics>'
        topics_xml "${sub[$1]}"
        echo '          </topics>'
        echo '        </subscribe>'
      fi
      echo '      </allow_rule>'
    fi
    echo '      <default>DENY</default>'
    echo '    </grant>'
    echo '  </permissions>'
    echo '</dds>'
  } >"$xml"
  chmod 0644 "$xml"
  sign_smime "$xml" "$out/permissions/$1.p7s"
}

make_governance() {
  [ -f "$out/governance.p7s" ] && return 0
  # Only authenticated participants join; every RTPS message after the handshake (discovery,
  # liveliness, every topic's data) is AES-GCM encrypted and authenticated with the keys of the
  # participant pair; every reader and writer needs a permission for its topic. No per-writer
  # keys: with Fast DDS 2.9.1 their per-pair token exchange now and then left a writer/reader
  # pair unmatched for good (docs/security.md, "Why participant-level").
  cat >"$out/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>NONE</discovery_protection_kind>
      <liveliness_protection_kind>NONE</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  chmod 0644 "$out/governance.xml"
  sign_smime "$out/governance.xml" "$out/governance.p7s"
}

# The transport descriptors and the <rtps> body of the plain "iwm_participant" profile, so
# the secure profiles use the same (loopback by default) transports.
transports_xml() {
  sed -n '/<transport_descriptors>/,/<\/transport_descriptors>/p' "$transport_profile"
}
rtps_body_xml() {
  sed -n '/<participant profile_name="iwm_participant">/,/<\/participant>/p' "$transport_profile" |
    sed -n '/<rtps>/,/<\/rtps>/p' | sed '1d;$d'
}

prop() { printf '            <property><name>%s</name><value>%s</value></property>\n' "$1" "$2"; }

write_profiles() {
  local xml="$out/secure.xml" body name
  body="$(rtps_body_xml)"
  [ -n "$body" ] || { echo "make-pki: no 'iwm_participant' profile in $transport_profile" >&2; exit 2; }
  {
    echo '<?xml version="1.0" encoding="UTF-8" ?>'
    echo "<!-- Generated by deploy/security/make-pki.sh for $out; do not edit. -->"
    echo '<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">'
    echo '  <profiles>'
    transports_xml | sed 's/^/  /;s/^  //'
    for name in $(ls "$out/identities" | sed -n 's/\.pem$//p' | sort); do
      [ -f "$out/permissions/$name.p7s" ] || continue
      echo "    <participant profile_name=\"iwm_participant.$name\">"
      echo '      <rtps>'
      echo "$body"
      echo '        <propertiesPolicy>'
      echo '          <properties>'
      prop dds.sec.auth.plugin builtin.PKI-DH
      prop dds.sec.auth.builtin.PKI-DH.identity_ca "file://$out/ca/identity_ca.pem"
      prop dds.sec.auth.builtin.PKI-DH.identity_certificate "file://$out/identities/$name.pem"
      prop dds.sec.auth.builtin.PKI-DH.private_key "file://$out/identities/$name.key"
      prop dds.sec.access.plugin builtin.Access-Permissions
      prop dds.sec.access.builtin.Access-Permissions.permissions_ca "file://$out/ca/permissions_ca.pem"
      prop dds.sec.access.builtin.Access-Permissions.governance "file://$out/governance.p7s"
      prop dds.sec.access.builtin.Access-Permissions.permissions "file://$out/permissions/$name.p7s"
      prop dds.sec.crypto.plugin builtin.AES-GCM-GMAC
      echo '          </properties>'
      echo '        </propertiesPolicy>'
      echo '      </rtps>'
      echo '    </participant>'
    done
    echo '  </profiles>'
    echo '</dds>'
  } >"$xml.tmp"
  chmod 0644 "$xml.tmp"
  mv "$xml.tmp" "$xml"
  echo "make-pki: wrote $xml"
}

if [ "$profiles_only" = 0 ]; then
  make_ca "iwm identity CA" identity_ca
  make_ca "iwm permissions CA" permissions_ca
  make_governance
  for name in $names; do
    if [ -n "$only" ] && [[ ",$only," != *",$name,"* ]]; then continue; fi
    make_identity "$name"
    make_permissions "$name"
  done
  echo "make-pki: identities and permissions for: $names"
fi
write_profiles
