#!/usr/bin/env bash
# Installs the Debian packages that ragrasp's build, tests and main job need, then builds into build/.
# Safe to run again: it installs only what is missing and rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ccache pkg-config clang-format
  libtorch-dev           # LibTorch 1.13 (CPU); an official LibTorch works too: RAGRASP_CMAKE_ARGS (docs/gpu.md)
  libopenblas0-openmp    # without it libtorch falls back to the reference BLAS: linear layers 3-5x slower
  libopencv-dev libyaml-cpp-dev libfmt-dev libgtest-dev
  libtinyxml2-dev nlohmann-json3-dev libcli11-dev
  libcpp-httplib-dev curl  # ragrasp serve, and its load script
  libgloo-dev            # c10d's Gloo backend: data-parallel training (train --nproc-per-node)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo > /dev/null || { echo "setup: ${missing[*]} missing; run this as root, or install sudo" >&2; exit 1; }
    sudo="sudo"
  fi
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${RAGRASP_CMAKE_ARGS:-}
cmake --build build -j"$(nproc)"
echo "setup: built build/ragrasp"
