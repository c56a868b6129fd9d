#!/usr/bin/env bash
# Installs the iwm systemd units of one host role, its environment file, config and Fast DDS
# profile (docs/deploy.md). Testable without systemd: --root installs below a directory.
#
#   deploy/install-units.sh --role workstation|ugv --address IP (--peers "IP ..." |
#                           --discovery-server IP:PORT) [options]
#
# Options:
#   --role R          workstation (camera, soil_surface, arm, probe [, sim], discovery server)
#                     or ugv (ugv, scheduler)
#   --address IP      this computer's address on the Wi-Fi/LAN link
#   --peers "IP ..."  the other computer(s): unicast initial peers, no multicast
#   --discovery-server IP:PORT
#                     use the Fast DDS discovery server at IP:PORT instead of initial peers;
#                     on the workstation whose address is IP the server unit is installed too
#   --domain N        DDS domain (default 0)
#   --with-sim        also run iwm_sim on this host (simulation only, no hardware)
#   --prefix DIR      where bin/ and lib/iwm/ go (default /usr/local)
#   --bin-dir DIR     the iwm_* executables (default PREFIX/bin)
#   --build-dir DIR   copy the executables from this build tree into --bin-dir first
#   --build-tree DIR  run the executables where a build tree has them (DIR/services/<svc>/),
#                     for a development machine; nothing is copied
#   --user NAME       user the services run as (default iwm)
#   --root DIR        install below DIR (a staging root; nothing is enabled or started)
#   --force           overwrite an existing iwm.env (default: keep it, it is the host's settings)
# Without --root, systemd is reloaded and the role's target enabled (not started).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
src="$(dirname "$here")"

role="" address="" peers="" server="" domain=0 with_sim=0 prefix=/usr/local bin_dir=""
build_dir="" build_tree="" user=iwm root="" force=0
usage() { sed -n '2,27p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "install-units: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --role) role="$2"; shift 2 ;;
    --address) address="$2"; shift 2 ;;
    --peers) peers="$2"; shift 2 ;;
    --discovery-server) server="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --with-sim) with_sim=1; shift ;;
    --prefix) prefix="$2"; shift 2 ;;
    --bin-dir) bin_dir="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --build-tree) build_tree="$(cd "$2" && pwd)"; shift 2 ;;
    --user) user="$2"; shift 2 ;;
    --root) root="$2"; shift 2 ;;
    --force) force=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

case "$role" in
  workstation) services="camera soil_surface arm probe" ;;
  ugv) services="ugv scheduler" ;;
  *) die "--role must be workstation or ugv" ;;
esac
[ "$with_sim" = 1 ] && services="sim $services"
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || die "--domain must be 0..232"
[[ "$user" =~ ^[a-z_][a-z0-9_-]*$ ]] || die "--user '$user' is not a user name"
[ -n "$bin_dir" ] || bin_dir="$prefix/bin"
if [ -n "$root" ]; then
  mkdir -p "$root"
  root="$(cd "$root" && pwd)"
fi

etc_dir=/etc/iwm
lib_dir="$prefix/lib/iwm"
doc_dir="$prefix/share/doc/iwm"
unit_dir=/etc/systemd/system
target="iwm-$role.target"
profile="$etc_dir/dds/$role.xml"
server_ip="" server_port=11811
if [ -n "$server" ]; then
  server_ip="${server%%:*}"
  [ "$server" = "$server_ip" ] || server_port="${server##*:}"
fi
with_server=0
[ "$role" = workstation ] && [ -n "$server" ] && [ "$server_ip" = "$address" ] && with_server=1

# The profile is generated now (to fail early on bad addresses) and again by iwm-profile.service
# at every start from iwm.env.
gen_env=(IWM_ROLE="$role" IWM_HOST_ADDRESS="$address" IWM_PEER_ADDRESSES="$peers"
         IWM_DISCOVERY_SERVER="$server" IWM_DDS_SHM=on)
env "${gen_env[@]}" "$here/gen-profile.sh" >/dev/null

mkdir -p "$root$unit_dir" "$root$etc_dir/dds" "$root$lib_dir" "$root$doc_dir" "$root$bin_dir"
if [ -n "$build_dir" ]; then
  [ -z "$build_tree" ] || die "give --build-dir or --build-tree, not both"
  for svc in $services; do
    exe="$build_dir/services/$svc/iwm_$svc"
    [ -x "$exe" ] || die "$exe is missing: build first (deploy/build.sh)"
    install -m 0755 "$exe" "$root$bin_dir/iwm_$svc"
  done
fi
install -m 0755 "$here/gen-profile.sh" "$root$lib_dir/gen-profile.sh"
install -m 0755 "$here/shm-clean.sh" "$root$lib_dir/shm-clean.sh"
install -m 0644 "$src/docs/deploy.md" "$root$doc_dir/deploy.md"
install -m 0644 "$src/config/dds/qos.xml" "$root$etc_dir/dds/qos.xml"
install -m 0644 "$src/config/dds/loopback.xml" "$root$etc_dir/dds/loopback.xml"
[ -f "$root$etc_dir/iwm.yaml" ] && [ "$force" = 0 ] ||
  install -m 0644 "$src/config/iwm.yaml" "$root$etc_dir/iwm.yaml"
# The calibration the config names (calibration_file, beside it): a greenhouse's own fit
# (iwm_scheduler calibrate) is kept like the config.
[ -f "$root$etc_dir/calibration.yaml" ] && [ "$force" = 0 ] ||
  install -m 0644 "$src/config/calibration.yaml" "$root$etc_dir/calibration.yaml"
env "${gen_env[@]}" "$here/gen-profile.sh" --output "$root$profile"

env_file="$root$etc_dir/iwm.env"
if [ -f "$env_file" ] && [ "$force" = 0 ]; then
  echo "install-units: keeping the existing $etc_dir/iwm.env (--force replaces it)"
else
  cat >"$env_file" <<EOF
# iwm settings of this host ($role), read by every iwm unit and by iwm-profile.service, which
# regenerates $profile from them at start: change an address here, then
# systemctl restart $target.
IWM_ROLE=$role
IWM_DOMAIN=$domain
IWM_CONFIG=$etc_dir/iwm.yaml
IWM_CONFIG_DIR=$etc_dir
IWM_DDS_PROFILE=$profile
IWM_LOG_LEVEL=info
IWM_HOST_ADDRESS=$address
IWM_PEER_ADDRESSES=$peers
IWM_DISCOVERY_SERVER=$server
IWM_DISCOVERY_ADDRESS=$server_ip
IWM_DISCOVERY_PORT=$server_port
IWM_DDS_SHM=on
IWM_DATABASE=/var/lib/iwm/iwm.db
EOF
fi

# fill TEMPLATE SERVICE
fill() {
  local exe_dir="$bin_dir"
  [ -n "$build_tree" ] && [ -n "$2" ] && exe_dir="$build_tree/services/$2"
  sed -e "s|@BIN_DIR@|$exe_dir|g" -e "s|@ETC_DIR@|$etc_dir|g" -e "s|@LIB_DIR@|$lib_dir|g" \
      -e "s|@DOC_DIR@|$doc_dir|g" -e "s|@TARGET@|$target|g" -e "s|@USER@|$user|g" \
      -e "s|@FASTDDS@|$(command -v fastdds || echo /usr/bin/fastdds)|g" \
      -e "s|@DISCOVERY_SERVER@|$(command -v fast-discovery-server || echo /usr/bin/fast-discovery-server)|g" \
      "$1"
}
units=()
for svc in $services; do units+=("iwm-$svc.service"); done
[ "$with_server" = 1 ] && units+=(iwm-discovery.service)
for u in "${units[@]}" iwm-profile.service; do
  svc="${u#iwm-}"
  svc="${svc%.service}"
  fill "$here/systemd/$u.in" "$svc" >"$root$unit_dir/$u"
  chmod 0644 "$root$unit_dir/$u"
done
{
  echo "# iwm services of the $role computer (deploy/install-units.sh)."
  echo "[Unit]"
  echo "Description=iwm $role services"
  echo "Documentation=file://$doc_dir/deploy.md"
  echo "Wants=iwm-profile.service ${units[*]}"
  echo
  echo "[Install]"
  echo "WantedBy=multi-user.target"
} >"$root$unit_dir/$target"
chmod 0644 "$root$unit_dir/$target"

echo "install-units: $role: ${units[*]} and $target in $root$unit_dir; settings in $root$etc_dir/iwm.env"
if [ -z "$root" ]; then
  id "$user" >/dev/null 2>&1 || echo "install-units: create the service user first: useradd --system $user"
  if command -v systemctl >/dev/null && [ -d /run/systemd/system ]; then
    systemctl daemon-reload
    systemctl enable "$target"
    echo "install-units: enabled $target; start it with: systemctl start $target"
  else
    echo "install-units: systemd is not running here; enable $target once it is"
  fi
fi
