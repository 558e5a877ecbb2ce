#!/usr/bin/env bash
# deploy/test.sh --sanitize [CTEST ARGS...]: every unit and integration test built with
# AddressSanitizer + UndefinedBehaviorSanitizer (GCC, -O1 -g, assertions on) into build-asan/
# (CURB_ASAN_BUILD_DIR), then run by CTest. Curb's code, curbd and the curb tool are
# instrumented; the Debian libraries (libtorch, Fast DDS, OpenCV, yaml-cpp) are not.
#
# Sanitizer settings (environment, also while gtest_discover_tests lists the tests at build time):
#   ASAN_OPTIONS  detect_leaks=1, abort_on_error=1 (a report fails the test), strict_init_order,
#                 detect_stack_use_after_return=0 (the default; libtorch's threads are not
#                 instrumented); suppressions for third-party code only in lsan.supp beside this.
#   UBSAN_OPTIONS halt_on_error=1 print_stacktrace=1 (UBSan reports are fatal: -fno-sanitize-recover).
# Excluded: curb_integration_install (builds a separate planner project against the installed,
# instrumented libraries without the sanitizer runtime: not a test of Curb's code) and
# DeploymentFiles (checks that every shared library of the release binaries comes from a
# package install-deps.sh installs; instrumented binaries link libasan and libubsan by design).
# CdrPreflight.BogusCountsAllocateNothing bounds the peak RSS growth of 14,572 decodes by 64 MiB;
# ASan's quarantine (256 MiB of freed memory held back to catch use-after-free) alone exceeds
# that (measured: +564 MiB): it runs again afterwards with quarantine_size_mb=0.
# Timing-bound tests (TIMING_BOUND below) assert latencies, deadlines or RSS growth that ASan's
# slowdown and quarantine change (measured in session 14: a rule-based check over 15 ms so never
# answered inline, a call 775 ms past its deadline while curbd restarts, +152 MiB RSS): they run
# under the sanitizers too, but only a sanitizer report fails them there (the plain suite checks
# their timing).
set -euo pipefail
cd "$(dirname "$0")/../../.."
BUILD_DIR="${CURB_ASAN_BUILD_DIR:-build-asan}"
JOBS="${CURB_JOBS:-2}"
SUPP="$PWD/tests/fuzz/sanitizers"
./deploy/install-deps.sh
export CCACHE_BASEDIR="$PWD"
export CCACHE_NOHASHDIR=1
# new_delete_type_mismatch=0: Fast DDS 2.9 (Debian's, not instrumented) deletes a 64-byte object
# as a 56-byte one in RTPSReader::~RTPSReader (every DataReader deletion: every integration test);
# ASan has no per-library suppression for that check, so it is off for the whole run.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_init_order=1:check_initialization_order=1:symbolize=1:new_delete_type_mismatch=0}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$SUPP/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1:suppressions=$SUPP/ubsan.supp}"
start=$(date +%s)
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build "$BUILD_DIR" -j"$JOBS"
built=$(date +%s)
echo "test_sanitized: build took $(( built - start )) s"
. ./deploy/dds-test-lock.sh
curb_dds_test_lock test_sanitized
TIMING_BOUND='Service\.VerdictsEqualTheInProcessOracleOnRealScenes|Faults\.KilledAndRestartedTenTimesWithoutAHungCallOrAWrongReply|Faults\.KilledClientsAndARequesterThatNeverReadsLeaveTheOthersServed'
rc=0
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 \
  -E "^(curb_integration_install|DeploymentFiles|CdrPreflight\.BogusCountsAllocateNothing|$TIMING_BOUND)\$" "$@" || rc=$?
# The timing-bound tests: a sanitizer report (ASan, LSan, UBSan) fails them, an assertion does not.
for t in ${TIMING_BOUND//|/ }; do
  out="$(ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 -R "^$t\$" 2>&1 || true)"
  if echo "$out" | grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer"; then
    echo "$out"
    echo "test_sanitized: $t: sanitizer report" >&2
    rc=1
  else
    echo "test_sanitized: $t: no sanitizer report ($(echo "$out" | grep -cE 'Failure$') timing assertions not checked here)"
  fi
done
ASAN_OPTIONS="$ASAN_OPTIONS:quarantine_size_mb=0:thread_local_quarantine_size_kb=0" \
  ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 -R '^CdrPreflight\.BogusCountsAllocateNothing$' || rc=1
echo "test_sanitized: tests took $(( $(date +%s) - built )) s (exit $rc)"
exit "$rc"
