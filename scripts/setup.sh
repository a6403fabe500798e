#!/usr/bin/env bash
# Installs what nvs needs on Debian 12 (when something is missing) and builds it into build/.
# Run as root, or as a user with sudo. Idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake python3
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools
  libeigen3-dev libopencv-dev libglm-dev catch2
  libcli11-dev nlohmann-json3-dev libtinyobjloader-dev zlib1g-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo "setup: error: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${NVS_CMAKE_ARGS:-}
cmake --build build -j "${NVS_JOBS:-2}"
