#!/usr/bin/env bash
# The test command of the README: installs dependencies, builds, runs every test with CTest.
# All DDS traffic of the tests stays on this machine (config/fastdds_loopback.xml).
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
./deploy/build.sh
ctest --test-dir "${CURB_BUILD_DIR:-build}" --output-on-failure --timeout 900 "$@"
