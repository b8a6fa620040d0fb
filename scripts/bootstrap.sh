#!/usr/bin/env bash
# Installs the Debian packages hjarl needs (only the missing ones), then configures and builds into build/.
# Idempotent: a second run installs nothing and rebuilds only what changed.
# Environment: HJARL_BUILD_DIR (default build), HJARL_NATIVE (ON: -march=native, OFF: portable), JOBS.
set -euo pipefail
cd "$(dirname "$0")/.."

# libsundials-dev (the rollout workers' integrators) pulls in PETSc, hypre, MPI and gfortran: the largest install.
PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev libssl-dev
  libeigen3-dev libsundials-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

BUILD_DIR="${HJARL_BUILD_DIR:-build}"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHJARL_NATIVE="${HJARL_NATIVE:-ON}" >/dev/null
cmake --build "$BUILD_DIR" -j "${JOBS:-$(nproc)}"
