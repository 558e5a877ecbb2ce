#!/usr/bin/env bash
# Installs every system package Curb needs on Debian 12 (bookworm).
# The one place that installs packages: quickstart.sh, test.sh, .ci/run and the container image
# (deploy/docker/Dockerfile) all call it.
# Idempotent and non-interactive: packages already present are not downloaded again.
#   install-deps.sh            what building, testing and running Curb need
#   install-deps.sh --runtime  only what the installed curbd and curb load at run time (the
#                              shared libraries they link; DeploymentFiles in tests/integration
#                              checks it) and the Fast DDS Discovery Server: the runtime stage
#                              of the image
set -euo pipefail

RUNTIME_PACKAGES=(
  libfastrtps2.9 libfastcdr1 fastdds-tools
  libtorch1.13 libopenblas0-pthread
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406
  libyaml-cpp0.7 libtinyxml2-9 libsystemd0
)

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libyaml-cpp-dev libtinyxml2-dev
  libgtest-dev libgmock-dev
  libtorch-dev libopenblas0-pthread
  cyclonedds-dev cyclonedds-tools
  python3 python3-rosidl python3-lark python3-empy python3-yaml binutils
  libsystemd-dev systemd
  iproute2
  openssl
  clang libclang-rt-14-dev llvm
)

case "${1:-}" in
  "") ;;
  --runtime) PACKAGES=("${RUNTIME_PACKAGES[@]}") ;;
  *) echo "usage: install-deps.sh [--runtime]" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
