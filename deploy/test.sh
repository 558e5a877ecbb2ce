#!/usr/bin/env bash
# The test command of the README: installs dependencies, builds, runs every test with CTest.
# All DDS traffic of the tests stays on this machine (config/fastdds_loopback.xml).
# --sanitize (first argument): the same tests built with -fsanitize=address,undefined into
# build-asan/ (tests/fuzz/sanitizers/test_sanitized.sh: options, suppressions, exclusions).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  shift
  exec ./tests/fuzz/sanitizers/test_sanitized.sh "$@"
fi
./deploy/install-deps.sh
./deploy/build.sh
. ./deploy/dds-test-lock.sh
curb_dds_test_lock test.sh
ctest --test-dir "${CURB_BUILD_DIR:-build}" --output-on-failure --timeout 900 "$@"
