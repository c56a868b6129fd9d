#!/usr/bin/env bash
# Writes the Fast DDS XML profile of one host of a two-computer deployment (docs/deploy.md), so
# that host addresses are set per deployment without editing XML by hand.
#
#   deploy/gen-profile.sh --role workstation|ugv --address IP [options] > profile.xml
#
# Options (each defaults to the environment variable in brackets, as in /etc/iwm/iwm.env):
#   --role R              workstation or ugv [IWM_ROLE]
#   --address IP          this host's address on the link to the other host [IWM_HOST_ADDRESS]
#   --peers "IP ..."      the other hosts' addresses: unicast initial peers [IWM_PEER_ADDRESSES]
#   --discovery-server IP:PORT
#                         use a Fast DDS discovery server (fast-discovery-server -i 0) instead
#                         of initial peers; every participant is its client [IWM_DISCOVERY_SERVER]
#   --shm on|off          shared memory between the processes of this host (default on) [IWM_DDS_SHM]
#   --output FILE         write here instead of stdout
#
# What it makes: UDPv4 bound to --address only (no other interface, no multicast: discovery goes
# to the initial peers or to the server), shared memory for processes on the same host (Fast DDS
# only uses it with participants whose host id matches, so never across computers), and a
# 30 s participant lease so a Wi-Fi gap of a few seconds does not drop the matches.
set -euo pipefail

role="${IWM_ROLE:-}"
address="${IWM_HOST_ADDRESS:-}"
peers="${IWM_PEER_ADDRESSES:-}"
server="${IWM_DISCOVERY_SERVER:-}"
shm="${IWM_DDS_SHM:-on}"
output=""

usage() { sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "gen-profile: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --role) role="$2"; shift 2 ;;
    --address) address="$2"; shift 2 ;;
    --peers) peers="$2"; shift 2 ;;
    --discovery-server) server="$2"; shift 2 ;;
    --shm) shm="$2"; shift 2 ;;
    --output) output="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

is_ipv4() {
  local ip="$1" IFS=.
  local -a parts
  [[ "$ip" =~ ^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$ ]] || return 1
  read -r -a parts <<<"$ip"
  for p in "${parts[@]}"; do [ "$p" -le 255 ] || return 1; done
}

case "$role" in
  workstation) segment=33554432 ;;  # point clouds (6.5 MB each) go through shared memory here
  ugv) segment=4194304 ;;           # only small messages on the UGV computer
  "") die "--role is required (workstation or ugv)" ;;
  *) die "--role must be workstation or ugv, not '$role'" ;;
esac
[ -n "$address" ] || die "--address is required (this host's IPv4 address on the link)"
is_ipv4 "$address" || die "--address '$address' is not an IPv4 address"
for p in $peers; do is_ipv4 "$p" || die "peer '$p' is not an IPv4 address"; done
server_ip=""
server_port=""
if [ -n "$server" ]; then
  server_ip="${server%%:*}"
  server_port="${server##*:}"
  [ "$server_port" != "$server" ] || server_port=11811
  is_ipv4 "$server_ip" || die "--discovery-server '$server' is not IP:PORT"
  [[ "$server_port" =~ ^[0-9]+$ ]] && [ "$server_port" -ge 1 ] && [ "$server_port" -le 65535 ] ||
    die "--discovery-server port '$server_port' is not a port"
elif [ -z "$peers" ]; then
  die "give --peers (unicast initial peers) or --discovery-server"
fi
case "$shm" in on|off) ;; *) die "--shm must be on or off, not '$shm'" ;; esac

# participant_xml NAME SHM(on|off): one <participant> profile on this host's transports.
participant_xml() {
  cat <<EOF
    <participant profile_name="$1">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
EOF
  [ "$2" = on ] && echo "          <transport_id>iwm_shm</transport_id>"
  cat <<EOF
          <transport_id>iwm_udp_link</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
EOF
  if [ -n "$server" ]; then
    cat <<EOF
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- The GUID prefix of "fast-discovery-server -i 0". -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4><address>$server_ip</address><port>$server_port</port></udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod><sec>1</sec></clientAnnouncementPeriod>
EOF
  fi
  cat <<EOF
            <leaseDuration><sec>30</sec></leaseDuration>
            <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>200000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <!-- Unicast only: no multicast listener, nothing sent to 239.255.0.1. -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>$address</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
EOF
  if [ -z "$server" ]; then
    echo "          <initialPeersList>"
    for p in $address $peers; do
      echo "            <locator><udpv4><address>$p</address></udpv4></locator>"
    done
    echo "          </initialPeersList>"
  fi
  cat <<EOF
        </builtin>
      </rtps>
    </participant>
EOF
}

emit() {
  cat <<EOF
<?xml version="1.0" encoding="UTF-8" ?>
<!--
  iwm Fast DDS profile, host role '$role', generated by deploy/gen-profile.sh
  (address $address, $(if [ -n "$server" ]; then echo "discovery server $server_ip:$server_port"; else echo "initial peers $peers"; fi), shared memory $shm).
  Regenerate instead of editing: docs/deploy.md.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
EOF
  if [ "$shm" = on ]; then
    cat <<EOF
      <transport_descriptor>
        <transport_id>iwm_shm</transport_id>
        <type>SHM</type>
        <segment_size>$segment</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
      </transport_descriptor>
EOF
  fi
  cat <<EOF
      <transport_descriptor>
        <transport_id>iwm_udp_link</transport_id>
        <type>UDPv4</type>
        <!-- Fast DDS sends to this host's own address over loopback, so 127.0.0.1 is needed
             too for processes of one host to reach each other (and the discovery server). -->
        <interfaceWhiteList>
          <address>$address</address>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>40</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

EOF
  participant_xml iwm_participant "$shm"
  cat <<EOF
    <!-- The scheduler moves only small samples, so it never uses shared memory: a scheduler
         restarted after a SIGKILL once matched nothing for 60 s (Fast DDS 2.9.1 does not
         always reconnect the shared-memory port a killed participant held; TOOLCHAIN.md,
         config/dds/loopback.xml). -->
EOF
  participant_xml iwm_participant.iwm_scheduler off
  cat <<EOF
    <!-- The dashboard moves only small samples too; without shared memory it also leaves out
         the segment every SHM participant maps. -->
EOF
  participant_xml iwm_participant.iwm_dashboard off
  cat <<EOF
  </profiles>
</dds>
EOF
}

if [ -n "$output" ]; then
  tmp="$(mktemp "${output}.XXXXXX")"
  emit >"$tmp"
  mv "$tmp" "$output"
else
  emit
fi
