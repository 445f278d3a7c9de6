#!/usr/bin/env bash
# Installs every Debian 12 package seampos needs to build, test, fuzz and run its
# integration tests (real gpsd, tshark, btmon, systemd-analyze). Idempotent.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang libclang-rt-14-dev lld
  # libraries the engine, drivers and daemon link
  libeigen3-dev libbluetooth-dev libnl-3-dev libnl-genl-3-dev zlib1g-dev libgpiod-dev
  libgps-dev libgtest-dev libgmock-dev nlohmann-json3-dev libtomlplusplus-dev
  libcli11-dev libspdlog-dev libfmt-dev libgeographiclib-dev libsystemd-dev
  libsqlite3-dev libpcap-dev libsodium-dev libbenchmark-dev pps-tools
  # real components the tests talk to
  gpsd gpsd-clients python3-gps python3-matplotlib tshark bluez iproute2 systemd valgrind time
  util-linux procps
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# tshark asks whether non-root users may capture; answer no without a prompt.
echo "wireshark-common wireshark-common/install-setuid boolean false" | $SUDO debconf-set-selections
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
