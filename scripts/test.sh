#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite.
#   ./scripts/test.sh          everything CI runs: format, proto lint, C++ tests,
#                              Python tests, the JS example, the Python wheel in
#                              a fresh venv, the sanitizer build and its tests,
#                              the threaded core tests under TSan, a benchmark
#                              smoke run with the ratio report, and the
#                              container image built and run offline (the RPC
#                              fuzzer runs in ctest, in both C++ builds)
#   ./scripts/test.sh --quick  inner loop: skips the wheel, sanitizers, benchmarks,
#                              the container
# Budget (docs/testing.md): well inside the 45 minutes CI allows on 2 cores.
set -euo pipefail
source "$(dirname "$0")/common.sh"
quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    *) echo "usage: $0 [--quick]" >&2; exit 2 ;;
  esac
done
start=$SECONDS

step "dependencies"
ensure_deps
ensure_npm
trap stop_server EXIT

step "format (clang-format, Google style)"
"$ROOT/scripts/check-format.sh"

step "proto lint (buf, STANDARD rules)"
"$ROOT/scripts/lint-proto.sh"
echo "buf lint: clean"

step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo

step "C++ tests"
(cd "$BUILD_DIR" && ctest --output-on-failure -j"$JOBS")

step "Python tests (build/python)"
(cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" "$PYTHON" -m pytest -q tests/python)

step "JavaScript example (Node, @grpc/grpc-js)"
start_server
node "$ROOT/client/js/example.js" "$SERVER_TARGET"
stop_server

if [ "$quick" -eq 0 ]; then
  step "Python wheel, installed into a fresh venv"
  rm -rf "$BUILD_DIR/wheel" "$BUILD_DIR/venv"
  "$PYTHON" -m pip wheel --quiet --no-build-isolation --no-deps \
    -w "$BUILD_DIR/wheel" "$BUILD_DIR/python"
  "$PYTHON" -m venv --system-site-packages "$BUILD_DIR/venv"
  "$BUILD_DIR/venv/bin/python" -m pip install --quiet --no-deps \
    --no-index "$BUILD_DIR"/wheel/d2delta-*.whl
  # What exercises the package's own code (every client method, TLS and
  # tokens); the server-side tests ran against build/python above.
  (cd "$ROOT/tests/python" && D2DELTA_PYTHON_INSTALLED=1 \
    D2DELTA_BUILD_DIR="$BUILD_DIR" "$BUILD_DIR/venv/bin/python" -m pytest -q \
    -p no:cacheprovider test_client.py test_motion.py test_jog.py test_cell.py \
    test_calibration_apply.py test_calibration_job.py test_security.py)

  step "C++ tests under AddressSanitizer + UBSan (build-asan)"
  # Every C++ test but the calibration fit's (the heaviest to compile; they
  # run in the normal build): the CI budget (docs/testing.md).
  # Without ccache: nothing reuses these objects, so they are not stored
  # (the build takes the same time either way; docs/testing.md).
  D2DELTA_CCACHE=off configure_and_build "$ROOT/build-asan" \
    -DCMAKE_BUILD_TYPE=Debug \
    -DD2DELTA_SANITIZE=ON -DD2DELTA_BUILD_BENCHMARKS=OFF \
    -DD2DELTA_BUILD_CALIBRATION_TESTS=OFF
  (cd "$ROOT/build-asan" && ctest --output-on-failure -j"$JOBS")

  step "C++ threaded core tests under ThreadSanitizer (build-tsan)"
  # The core, controller and simulator only: Debian's gRPC and Abseil are
  # not built for TSan (docs/testing.md). The tests whose code runs on more
  # than one thread: the controller's loop thread against callers, the
  # simulator, the lease, the loop timing.
  tsan_tests=(controller_test controller_allocation_test sim_backend_test
              lease_test loop_timing_test)
  cmake -S "$ROOT" -B "$ROOT/build-tsan" "$(ccache_args off)" -DD2DELTA_TSAN=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build "$ROOT/build-tsan" -j"$JOBS" --target "${tsan_tests[@]}"
  # Only those are built; the others show up as *_NOT_BUILT.
  (cd "$ROOT/build-tsan" &&
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
    ctest --output-on-failure -j"$JOBS" -E "_NOT_BUILT")

  step "load and soak smoke run (d2load, 8 s; docs/performance.md has a long run)"
  "$BUILD_DIR/bin/d2load" --server "$BUILD_DIR/bin/d2deltad" --seconds 8 \
    --clients 6 --watchers 4

  step "benchmark smoke run (ratios are reported, not gated: see docs/performance.md)"
  "$ROOT/scripts/bench.sh" --short

  step "container image, built and run offline (docs/deploy.md)"
  "$ROOT/scripts/container-test.sh"
fi

step "all tests passed in $((SECONDS - start)) s"
