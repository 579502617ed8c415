#!/usr/bin/env bash
# Installs the Debian packages NeuralBundler needs (idempotent) and builds it in Release.
# Usage: scripts/setup.sh [build-dir]   (default: build). Set NB_SKIP_APT=1 to skip the install step,
# NB_WERROR=ON to make compiler warnings errors (as CI does).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"

packages=(cmake ninja-build g++ pkg-config libtorch-dev libopencv-dev libceres-dev libeigen3-dev
          libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libgloo-dev libgtest-dev python3-torch python3-numpy
          clang-format)
if [ "${NB_SKIP_APT:-0}" != 1 ]; then
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
    echo "setup: installing ${missing[*]}"
    $sudo_cmd apt-get -o DPkg::Lock::Timeout=600 update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
      --no-install-recommends "${missing[@]}"
  fi
fi

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DNB_WERROR="${NB_WERROR:-OFF}"
cmake --build "$build" -j "$(nproc)"
