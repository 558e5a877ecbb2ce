# Sourced by deploy/test.sh and tests/fuzz/sanitizers/test_sanitized.sh before they run CTest:
# one Curb test suite at a time per host. The tests use fixed DDS domains (integration 100-179,
# benchmarks 180-189) on loopback, so two suites running at once on one host receive each other's
# samples and fail in ways that look like bugs. curb_dds_test_lock NAME takes an exclusive flock
# on $CURB_DDS_TEST_LOCK (default /tmp/curb-dds-tests.lock), held until the calling script exits;
# when another suite holds it, it says so and waits.
curb_dds_test_lock() {
  local lock="${CURB_DDS_TEST_LOCK:-/tmp/curb-dds-tests.lock}"
  exec 9>>"$lock"
  if ! flock -n 9; then
    echo "$1: another Curb test suite is running on this host (lock $lock); waiting for it to finish" >&2
    flock 9
  fi
}
