#!/usr/bin/env bash
# Builds Curb's libFuzzer targets (tests/fuzz, GitHub issue 15) with clang and
# -fsanitize=fuzzer,address,undefined into ./build-fuzz and runs each of them.
#
#   deploy/fuzz.sh                       build, then fuzz every target for 60 s
#   deploy/fuzz.sh --time 600            ... for 600 s per target
#   deploy/fuzz.sh --runs 1000000        ... until 1,000,000 executions per target or --time
#                                        seconds, whichever comes first
#   deploy/fuzz.sh --ci                  replay every committed corpus, then fuzz each target 30 s
#   deploy/fuzz.sh --replay              replay the corpora only
#   deploy/fuzz.sh --targets "dds ngsim" only these targets (names without curb_fuzz_: ngsim
#                                        commonroad config model_metadata model_dir dds dds_backend)
#   deploy/fuzz.sh --no-build            use the binaries already in build-fuzz
#
# The committed seeds (tests/fuzz/corpus/<target>) are read only; what a run discovers goes to
# build-fuzz/fuzz/corpus/<target>, crash inputs to build-fuzz/fuzz/artifacts/<target>/ and
# each run's log to build-fuzz/fuzz/logs/<target>.<replay|fuzz>.log. Prints one line per target (executions,
# seconds, crash or not); exits 1 when any target crashed (or found a leak, a timeout or an
# out-of-memory input), 2 on a usage or build error. Fuzzing runs under nice, one target at a
# time (libFuzzer uses one core).
set -euo pipefail
cd "$(dirname "$0")/.."

ALL_TARGETS=(ngsim commonroad config model_metadata model_dir dds dds_backend)
TIME=""
RUNS=""
CI_MODE=0
REPLAY_ONLY=0
BUILD=1
TARGETS=("${ALL_TARGETS[@]}")
BUILD_DIR="${CURB_FUZZ_BUILD_DIR:-build-fuzz}"
JOBS="${CURB_JOBS:-2}"

usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --time) TIME="$2"; shift 2 ;;
    --runs) RUNS="$2"; shift 2 ;;
    --ci) CI_MODE=1; shift ;;
    --replay) REPLAY_ONLY=1; shift ;;
    --targets) read -r -a TARGETS <<< "$2"; shift 2 ;;
    --no-build) BUILD=0; shift ;;
    -h|--help) usage ;;
    *) echo "fuzz.sh: unknown option $1" >&2; usage ;;
  esac
done
if [ -z "$TIME" ]; then
  if [ "$CI_MODE" = 1 ]; then TIME=30; else TIME=60; fi
fi
for t in "${TARGETS[@]}"; do
  case " ${ALL_TARGETS[*]} " in *" $t "*) ;; *) echo "fuzz.sh: unknown target $t (${ALL_TARGETS[*]})" >&2; exit 2 ;; esac
done

if [ "$BUILD" = 1 ]; then
  ./deploy/install-deps.sh
  # ccache hits across clones in other folders (CI builds a fresh clone): paths relative to here.
  export CCACHE_BASEDIR="$PWD"
  export CCACHE_NOHASHDIR=1
  build_start=$(date +%s)
  # Every Curb library the targets link is instrumented (coverage for libFuzzer, ASan, UBSan);
  # -O1 with line tables, assertions on (no NDEBUG). Third-party libraries are Debian's.
  FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCURB_BUILD_FUZZERS=ON -DCURB_BUILD_TESTS=OFF -DCURB_BUILD_SERVER=ON > /tmp/curb_fuzz_configure.$$.log 2>&1 || {
      cat /tmp/curb_fuzz_configure.$$.log >&2; rm -f /tmp/curb_fuzz_configure.$$.log; exit 2; }
  rm -f /tmp/curb_fuzz_configure.$$.log
  build_targets=()
  for t in "${TARGETS[@]}"; do build_targets+=("curb_fuzz_$t"); done
  cmake --build "$BUILD_DIR" -j"$JOBS" --target "${build_targets[@]}" || exit 2
  echo "fuzz.sh: build took $(( $(date +%s) - build_start )) s"
fi

BIN="$BUILD_DIR/bin"
WORK="$BUILD_DIR/fuzz"
mkdir -p "$WORK/logs"
# The targets write every input to a file under $TMPDIR (the loaders read paths) and the model
# writers fsync: on a disk that costs most of an execution, so the files go to tmpfs when there
# is one (CURB_FUZZ_TMPDIR overrides).
fuzz_tmp="${CURB_FUZZ_TMPDIR:-/dev/shm}"
if [ -d "$fuzz_tmp" ] && [ -w "$fuzz_tmp" ]; then export TMPDIR="$fuzz_tmp"; fi
# Crash on the first report of either sanitizer, with a stack trace. The targets create their
# temporary files under $TMPDIR. malloc_context_size=5: ASan keeps the stack of every allocation
# and free in a depot that never shrinks; with the default 30 frames, yaml-cpp's recursive parser
# makes new stacks all the time and the model.yaml target's RSS grew to 1 GB in 200,000
# executions (past -rss_limit_mb before 10^6; with no stacks and no quarantine it stays at 92 MB,
# so the growth is ASan's, not Curb's). A report still shows the full stack of the fault itself
# and 5 frames of where the memory was allocated and freed.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1:malloc_context_size=5}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

# The seeds of a target (dds_backend reads the samples of dds).
seeds_of() {
  case "$1" in
    dds_backend) echo tests/fuzz/corpus/dds ;;
    *) echo "tests/fuzz/corpus/$1" ;;
  esac
}

# Per-target options: the model directory loader runs libtorch (slower, more memory).
target_options() {
  case "$1" in
    model_dir) echo "-timeout=60 -rss_limit_mb=4096" ;;
    *) echo "-timeout=30 -rss_limit_mb=2048" ;;
  esac
}

failed=0
summary=()
run_target() {  # run_target NAME MODE(replay|fuzz)
  local t="$1" mode="$2"
  local exe="$BIN/curb_fuzz_$t"
  local seeds
  seeds=$(seeds_of "$t")
  local dict="tests/fuzz/dict/${t%_backend}.dict"
  local log="$WORK/logs/$t.$mode.log"
  local artifacts="$WORK/artifacts/$t/"
  local found="$WORK/corpus/$t"
  if [ ! -x "$exe" ]; then echo "fuzz.sh: $exe missing (build first)" >&2; exit 2; fi
  mkdir -p "$artifacts" "$found"
  local args=(-artifact_prefix="$artifacts" -print_final_stats=1 $(target_options "$t"))
  [ -f "$dict" ] && args+=(-dict="$dict")
  local start rc=0
  start=$(date +%s)
  if [ "$mode" = replay ]; then
    # Every committed seed (and what earlier runs found) once, no mutation.
    nice -n 10 "$exe" "${args[@]}" -runs=0 "$found" "$seeds" > "$log" 2>&1 || rc=$?
  else
    args+=(-max_total_time="$TIME")
    [ -n "$RUNS" ] && args+=(-runs="$RUNS")
    nice -n 10 "$exe" "${args[@]}" "$found" "$seeds" > "$log" 2>&1 || rc=$?
  fi
  local secs=$(( $(date +%s) - start ))
  local execs
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  [ -z "$execs" ] && execs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  local result="ok"
  if [ "$rc" -ne 0 ] || grep -qE '^==[0-9]+==ERROR|runtime error:|^SUMMARY: (Address|Undefined|Leak)|ERROR: libFuzzer' "$log"; then
    # What libFuzzer wrote: crash-*, timeout-*, oom-* or leak-* (slow-unit-* is only a note).
    local kind
    kind=$(grep -oE "Test unit written to [^ ]*/(crash|timeout|oom|leak)-" "$log" | tail -1 | sed -E 's/.*\/(crash|timeout|oom|leak)-$/\1/')
    result="FOUND ${kind:-crash} (exit $rc; see $log and $artifacts)"
    failed=1
  fi
  summary+=("$(printf '%-16s %-6s %12s execs %6s s  %s' "$t" "$mode" "${execs:-?}" "$secs" "$result")")
  echo "${summary[-1]}"
}

total_start=$(date +%s)
for t in "${TARGETS[@]}"; do
  if [ "$CI_MODE" = 1 ] || [ "$REPLAY_ONLY" = 1 ]; then run_target "$t" replay; fi
  if [ "$REPLAY_ONLY" = 0 ]; then run_target "$t" fuzz; fi
done
echo "== fuzz.sh summary ($(( $(date +%s) - total_start )) s of runs)"
printf '%s\n' "${summary[@]}"
if [ "$failed" -ne 0 ]; then
  echo "fuzz.sh: a target crashed, hung or ran out of memory; the inputs are in $WORK/artifacts/"
  exit 1
fi
echo "fuzz.sh: no crash"
