#!/usr/bin/env bash
# Installs the iwm systemd units of one host role, its environment file, config and Fast DDS
# profile (docs/deploy.md). Testable without systemd: --root installs below a directory.
#
#   deploy/install-units.sh --role workstation|ugv --address IP (--peers "IP ..." |
#                           --discovery-server IP:PORT) [options]
#
# Options:
#   --pki DIR         DDS Security (the default for two hosts): DIR is what
#                     deploy/security/make-pki.sh --out DIR made, on the machine that keeps the
#                     CA keys. This role's identities and permissions, the CA certificates and
#                     the governance are installed in /etc/iwm/pki (never a CA key); the
#                     services run on the secure profile, regenerated with the host's
#                     transports at every start
#   --insecure        an open domain instead (a closed network only: docs/security.md says
#                     what anyone on the domain can then do); one of --pki and --insecure is
#                     required
#   --role R          workstation (camera, soil_surface, arm, probe [, sim], discovery server)
#                     or ugv (ugv, scheduler, dashboard)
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
build_dir="" build_tree="" user=iwm root="" force=0 pki="" insecure=0
usage() { sed -n '2,36p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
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
    --pki) pki="$2"; shift 2 ;;
    --insecure) insecure=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

case "$role" in
  workstation) services="camera soil_surface arm probe" ;;
  ugv) services="ugv scheduler dashboard" ;;
  *) die "--role must be workstation or ugv" ;;
esac
[ "$with_sim" = 1 ] && services="sim $services"
if [ -n "$pki" ] && [ "$insecure" = 1 ]; then die "give --pki DIR or --insecure, not both"; fi
if [ -z "$pki" ] && [ "$insecure" = 0 ]; then
  die "two hosts share a network, so the graph runs with DDS Security: give --pki DIR (made by
  deploy/security/make-pki.sh --out DIR where the CA keys are kept), or --insecure for an open
  domain on a closed network (docs/security.md: anyone on it reads everything and can command)"
fi
if [ -n "$pki" ]; then
  [ -d "$pki" ] || die "--pki $pki: no such directory"
  pki="$(cd "$pki" && pwd)"
  for f in ca/identity_ca.pem ca/permissions_ca.pem governance.p7s; do
    [ -f "$pki/$f" ] || die "--pki $pki: no $f (make it with deploy/security/make-pki.sh --out $pki)"
  done
  for svc in $services; do
    for f in "identities/iwm_$svc.pem" "identities/iwm_$svc.key" "permissions/iwm_$svc.p7s"; do
      [ -f "$pki/$f" ] || die "--pki $pki: no $f for iwm_$svc (make-pki.sh --out $pki issues it)"
    done
  done
fi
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
transport_profile="$etc_dir/dds/$role.xml"
pki_dir="$etc_dir/pki"
profile="$transport_profile"
[ -n "$pki" ] && profile="$pki_dir/secure.xml"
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
install -m 0755 "$here/security/make-pki.sh" "$root$lib_dir/make-pki.sh"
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
env "${gen_env[@]}" "$here/gen-profile.sh" --output "$root$transport_profile"
if [ -n "$pki" ]; then
  # This host's share of the PKI: the CA certificates (never their keys), the governance, and
  # the identity and permissions of each service of the role; a private key readable by the
  # service user only.
  mkdir -p "$root$pki_dir/ca" "$root$pki_dir/identities" "$root$pki_dir/permissions"
  install -m 0644 "$pki/ca/identity_ca.pem" "$pki/ca/permissions_ca.pem" "$root$pki_dir/ca/"
  install -m 0644 "$pki/governance.p7s" "$root$pki_dir/governance.p7s"
  [ -f "$pki/governance.xml" ] && install -m 0644 "$pki/governance.xml" "$root$pki_dir/governance.xml"
  owner=()
  [ -z "$root" ] && id "$user" >/dev/null 2>&1 && owner=(-o "$user")
  for svc in $services; do
    install -m 0644 "$pki/identities/iwm_$svc.pem" "$root$pki_dir/identities/"
    install -m 0600 "${owner[@]}" "$pki/identities/iwm_$svc.key" "$root$pki_dir/identities/"
    install -m 0644 "$pki/permissions/iwm_$svc.p7s" "$root$pki_dir/permissions/"
    [ -f "$pki/permissions/iwm_$svc.xml" ] &&
      install -m 0644 "$pki/permissions/iwm_$svc.xml" "$root$pki_dir/permissions/"
  done
  # The secure profile from the host's transports (iwm-profile.service writes it again at
  # every start); its file:// paths are the installed ones, also when staged below --root.
  "$here/security/make-pki.sh" --profiles-only --out "$root$pki_dir" \
      --transport-profile "$root$transport_profile" >/dev/null
  [ -z "$root" ] || sed -i "s|$root/|/|g" "$root$profile"
fi

if [[ " $services " == *" dashboard "* ]]; then
  # The operators' token of the dashboard (docs/dashboard.md), made now, readable by the
  # service user only; kept when there is one.
  token_file="$root/var/lib/iwm/dashboard.token"
  if [ ! -s "$token_file" ]; then
    mkdir -p "$(dirname "$token_file")"
    (umask 077 && openssl rand -hex 32 >"$token_file")
    [ -z "$root" ] && id "$user" >/dev/null 2>&1 && chown "$user" "$token_file"
    echo "install-units: the dashboard's operator token is in /var/lib/iwm/dashboard.token (0600)"
  fi
fi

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
IWM_DDS_TRANSPORT_PROFILE=$transport_profile
IWM_SECURITY=$([ -n "$pki" ] && echo pki || echo none)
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
if [ -n "$pki" ]; then
  echo "install-units: DDS Security on: identities of ${services// /, } in $root$pki_dir, profile $root$profile"
else
  echo "install-units: WARNING: an open DDS domain (--insecure): anyone on the network reads the soil data and can command the arm and the UGV (docs/security.md)"
fi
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
