#!/usr/bin/env bash
# Installs the Debian 12 packages iwm needs to build, test and run (idempotent: installs only
# what is missing; nothing when everything is there). Run as root (or with sudo available).
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build ccache pkg-config
  # middleware: Fast DDS, its IDL code generator and tools (fastdds shm clean, discovery server)
  libfastrtps-dev fastddsgen fastdds-tools
  # algorithms
  libeigen3-dev libpcl-dev libopencv-dev liboctomap-dev
  # ChArUco detection for the hand-eye calibration (OpenCV aruco)
  libopencv-contrib-dev
  # config, logging, CLI, JSON, persistence, systemd readiness and watchdog (sd_notify)
  libyaml-cpp-dev libspdlog-dev libcli11-dev nlohmann-json3-dev libsqlite3-dev sqlite3 libsystemd-dev
  # the dashboard: HTTP(S) server, charts served from this host (no CDN)
  libcpp-httplib-dev libjs-chart.js
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # pseudo-terminals for the device tests (the serial probe)
  socat
  # the launcher and the system tests
  procps psmisc iproute2
  # two-host system tests (namespaces, packet loss), DDS Security PKI, libFuzzer harnesses
  nftables openssl clang libclang-rt-14-dev
)
if [ "${IWM_WITH_INTEROP:-1}" = "1" ]; then
  # another vendor's DDS for the interop tests (idlc generates C from our IDL)
  packages+=(cyclonedds-dev cyclonedds-tools)
fi

if [ "${IWM_WITH_BROWSER:-1}" = "1" ]; then
  # the dashboard's tests in a real browser (ctest label browser): headless Chromium, Selenium
  packages+=(chromium chromium-driver python3-selenium)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
echo "install-deps: (a bare machine pulls ~535 packages, ~1.9 GB, ~3-4 minutes)"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
