#!/usr/bin/env bash
# Installs every Debian package pitseg needs to build, test and run. Idempotent: a second run
# only checks. Usage: sudo tools/setup/install-deps.sh   (or as root)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libpcl-dev libopencv-dev libboost-all-dev libyaml-cpp-dev libspdlog-dev libeigen3-dev
  libpcap-dev zlib1g-dev libgeographiclib-dev libcli11-dev libsystemd-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
  python3 can-utils systemd procps file adduser
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "pitseg: all ${#packages[@]} build packages already installed"
  exit 0
fi

echo "pitseg: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
