#!/usr/bin/env bash
# Runs the benchmarks and prints the ratios against the baselines measured in
# the same run (targets in docs/dev/performance.md).
#   ./scripts/bench.sh            full run (about two minutes, then the memory
#                                 measurement, 1e6 calls, about 100 s)
#   ./scripts/bench.sh --short    quick smoke run (CI), ratios are noisier
#   ./scripts/bench.sh --check    full run, exit 1 if a target is missed
# The calibration fit (bench_calibration) runs scipy's least_squares on the
# same samples as its baseline (bench/scipy_calibration.py, a child process),
# with more, interleaved repetitions. The Modbus bus cycle (bench_modbus_bus,
# two fake drives on loopback TCP) runs in real time, a bus cycle per
# iteration: its shorter min time keeps it to 20-25 s (--short: 5-8 s); its
# repetitions are interleaved with the baseline's too. The control-loop
# timing soak (about 3 minutes) is separate:
#   build/bin/bench_loop_timing --seconds 60 --json build/loop_timing.json
set -euo pipefail
source "$(dirname "$0")/common.sh"
min_time=1.0
calib_min_time=0.3
bus_min_time=0.25
check=""
for arg in "$@"; do
  case "$arg" in
    --short) min_time=0.05; calib_min_time=0.05; bus_min_time=0.05 ;;
    --check) check="--check" ;;
    *) echo "unknown option $arg" >&2; exit 2 ;;
  esac
done
benches=(bench_kinematics bench_rpc bench_hand_over bench_planning
         bench_calibration bench_modbus_bus)
calib_fit="$BUILD_DIR/calibration_fit.json"
for bench in "${benches[@]}" bench_rpc_memory; do
  [ -x "$BUILD_DIR/bin/$bench" ] || { configure_and_build "$BUILD_DIR"; break; }
done
outs=()
for bench in "${benches[@]}"; do
  out="$BUILD_DIR/$bench.json"
  args=(--benchmark_min_time="$min_time" --benchmark_repetitions=3)
  if [ "$bench" = bench_calibration ]; then
    args=(--samples_out="$BUILD_DIR/calibration_samples.csv"
          --fit_out="$calib_fit" --python="$PYTHON"
          --scipy_script="$ROOT/bench/scipy_calibration.py"
          --benchmark_min_time="$calib_min_time" --benchmark_repetitions=9
          --benchmark_enable_random_interleaving=true)
  elif [ "$bench" = bench_modbus_bus ]; then
    args=(--benchmark_min_time="$bus_min_time" --benchmark_repetitions=3
          --benchmark_enable_random_interleaving=true)
  fi
  "$BUILD_DIR/bin/$bench" "${args[@]}" --benchmark_report_aggregates_only=true \
    --benchmark_out="$out" --benchmark_out_format=json >/dev/null 2>&1 || {
    echo "$bench failed; run it by hand to see why" >&2
    exit 1
  }
  outs+=("$out")
done
"$PYTHON" "$ROOT/bench/report_ratios.py" "${outs[@]}" \
  --calibration-fit="$calib_fit" $check
if [ "$min_time" != "0.05" ]; then
  echo "server memory (bench_rpc_memory, 1e6 calls):"
  "$BUILD_DIR/bin/bench_rpc_memory" --calls 1000000 | sed 's/^/  /'
fi
