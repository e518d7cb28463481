#!/usr/bin/env bash
# Installs every build, test and benchmark dependency of shapekit from Debian's packages (Debian 12).
# Usage: scripts/install-deps.sh   (PyTorch is part of it: shapekit.torch's tests and the runtime benchmark need it;
# --with-bench is still accepted and changes nothing)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libopenmesh-dev libassimp-dev libflann-dev liblz4-dev
  nlohmann-json3-dev libcli11-dev libstb-dev libssl-dev libhwy-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libceres-dev libopencv-dev
  pybind11-dev python3-dev python3-numpy python3-sklearn python3-jsonschema python3-torch
  python3-venv python3-setuptools python3-wheel dpkg-dev
  chromium
  libjs-three
  clang libclang-rt-14-dev
)

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "all dependencies already installed"
fi
