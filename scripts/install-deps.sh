#!/usr/bin/env bash
# Installs everything a fresh Debian 12 machine lacks to build and test fsdvln: compiler,
# cmake, pkg-config and every -dev package (Debian packages only, nothing downloaded else).
#   scripts/install-deps.sh              apt-get update, then install
#   scripts/install-deps.sh --if-missing do nothing when every package is already installed
set -euo pipefail
PACKAGES=(
  ca-certificates g++ make cmake pkg-config git
  libbullet-dev liboctomap-dev libosmesa6-dev libopencv-dev
  libeigen3-dev nlohmann-json3-dev catch2 libcli11-dev clang-format
  libopenmpi-dev openmpi-bin
  pybind11-dev python3-dev python3-numpy python3-pytest python3-torch
)
if [ "${1:-}" = "--if-missing" ]; then
  missing=0
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing=1
  done
  if [ "$missing" = 0 ]; then
    echo "install-deps: every package is installed"
    exit 0
  fi
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${PACKAGES[@]}"
