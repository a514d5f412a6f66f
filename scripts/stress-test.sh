#!/usr/bin/env bash
# Runs the real-time-sensitive tests again and again while CPU-burning
# processes keep both cores busy, and reports the failures per test and the
# worst wall-clock figures the tests reported (docs/dev/testing.md, "Proof under
# load"). Not part of CI (it takes 15 to 25 minutes); run it after a change
# to the control loop, the motion service, a backend or a timing test.
#
#   ./scripts/stress-test.sh [--runs N] [--burners K] [--stalls MS] [--out DIR]
#       --runs N      repetitions (default 5)
#       --burners K   busy-loop processes at nice 0 beside the tests
#                     (default 2: both cores of the CI machine)
#       --stalls MS   also pause the whole machine for MS/2 to MS ms about
#                     every 500 ms with a SCHED_FIFO priority-99 spinner on
#                     every CPU (scripts/stall_injector.py): what a VM's host
#                     does when it takes the CPUs away, which stops even the
#                     real-time control loop (default: none)
#       --out DIR     where the JUnit XML of every run goes
#                     (default build/stress)
#
# The tests: the C++ controller, motion, cell, server, client, capture,
# Modbus and fuzzer binaries (run one at a time, as ctest's RUN_SERIAL does),
# and the whole Python suite (motion, jog, faults, Modbus, the paper-circle
# example, and the rest). Exit status 1 if any test failed in any run.
set -euo pipefail
# One compound command: bash reads it whole before it runs, so editing
# this file during a run (it takes a while) cannot break the run.
{
source "$(dirname "$0")/common.sh"

runs=5
burners=2
stall_ms=0
out="$BUILD_DIR/stress"
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --burners) burners="$2"; shift 2 ;;
    --stalls) stall_ms="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "usage: $0 [--runs N] [--burners K] [--stalls MS] [--out DIR]" >&2
       exit 2 ;;
  esac
done

cpp_tests=(controller_test controller_allocation_test controller_threads_test
           sim_backend_test lease_test loop_timing_test jog_test
           motion_service_test motion_runtime_test hand_over_test
           cell_service_test server_test calibration_service_test
           calibration_jobs_test client_motion_test capture_test
           modbus_backend_test fake_drive_test)
for t in "${cpp_tests[@]}" d2deltad d2fuzz; do
  [ -x "$BUILD_DIR/bin/$t" ] || {
    echo "missing $BUILD_DIR/bin/$t: build first (cmake --build build -j2)" >&2
    exit 1
  }
done

mkdir -p "$out"
out="$(cd "$out" && pwd)"
rm -rf "${out:?}"/run*
pids=()
stop_burners() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_burners EXIT
for _ in $(seq "$burners"); do
  nice -n 0 bash -c 'while :; do :; done' &
  pids+=($!)
done
if [ "$stall_ms" != 0 ]; then
  # One schedule for every CPU: the whole machine pauses at once.
  seed=$RANDOM
  for cpu in $(seq 0 $(($(nproc) - 1))); do
    "$PYTHON" "$ROOT/scripts/stall_injector.py" "$cpu" "$stall_ms" 500 "$seed" &
    pids+=($!)
  done
fi
echo "stress: $runs runs, $burners busy-loop processes at nice 0 on $(nproc) cores," \
  "stalls of up to ${stall_ms} ms"
"$ROOT/scripts/realtime-check.sh" || true

start=$SECONDS
for run in $(seq "$runs"); do
  dir="$out/run$run"
  mkdir -p "$dir"
  step "run $run of $runs"
  for t in "${cpp_tests[@]}"; do
    # A failing test is counted from its XML, not allowed to end the script.
    (cd "$BUILD_DIR" && "bin/$t" --gtest_output="xml:$dir/$t.xml" \
      >"$dir/$t.log" 2>&1) || echo "  $t: failures (see $dir/$t.log)"
  done
  (cd "$BUILD_DIR" && ctest -R '^rpc_fuzz_smoke$' --output-junit "$dir/fuzz.xml" \
    >"$dir/fuzz.log" 2>&1) || echo "  rpc_fuzz_smoke: failed (see $dir/fuzz.log)"
  (cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" "$PYTHON" -m pytest -q \
    -p no:cacheprovider --junitxml="$dir/python.xml" tests/python \
    >"$dir/python.log" 2>&1) || echo "  python: failures (see $dir/python.log)"
done
echo "stress: $runs runs in $((SECONDS - start)) s"
stop_burners
trap - EXIT
"$PYTHON" "$ROOT/scripts/stress_report.py" "$out"
exit
}
