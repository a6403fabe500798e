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
source scripts/packages.sh
ensure_packages "${packages[@]}"

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${NVS_CMAKE_ARGS:-}
cmake --build build -j "${NVS_JOBS:-2}"
