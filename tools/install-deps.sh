#!/usr/bin/env bash
# Installs everything gim needs to build, test and benchmark on Debian 12 (bookworm).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libglm-dev libeigen3-dev libtinygltf-dev libopenimageio-dev openimageio-tools doctest-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools
  libmeshoptimizer-dev libsuitesparse-dev libcgal-dev clang nlohmann-json3-dev
)
# Node.js runs the Khronos glTF validator; a Node.js that brings its own npm (NodeSource) is kept.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
else
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "install-deps: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The Khronos glTF validator (npm), which the tests run on every glTF gim writes.
bash "$(dirname "$0")/install-gltf-validator.sh"
bash "$(dirname "$0")/install-gltfpack.sh"
