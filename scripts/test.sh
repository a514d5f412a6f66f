#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite.
#   ./scripts/test.sh          everything CI runs: format, proto lint, C++ tests,
#                              the TypeScript client, the web HMI in Chromium, the
#                              Python suite against the wheel installed in a
#                              fresh venv, the docs test (every block of the
#                              user docs against a real server), the sanitizer
#                              build and its tests, the threaded core tests
#                              under TSan, a load smoke run, a benchmark smoke
#                              run with the ratio report, and the container
#                              image built and run offline (the RPC fuzzer runs
#                              in ctest, in both C++ builds)
#   ./scripts/test.sh --quick  inner loop: the Python suite against build/python
#                              instead of the wheel; skips sanitizers, load and
#                              benchmark runs, the container
# With CI=true (.ci/run sets it) a test that would skip because a tool is
# missing or did not start fails instead, and so does a machine that refuses
# SCHED_FIFO (docs/dev/testing.md).
# Budget (docs/dev/testing.md): at most 35 minutes from a cold cache on 2 cores
# (CI allows 45); the table at the end gives each step's time.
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
prepare_pid=""
asan_pid=""
stop_prepare() {
  if [ -n "$prepare_pid" ]; then kill -TERM -- "-$prepare_pid" 2>/dev/null || true; fi
}
stop_asan() {
  if [ -n "$asan_pid" ]; then kill -TERM -- "-$asan_pid" 2>/dev/null || true; fi
}
trap 'stop_server; stop_prepare; stop_asan; step_table' EXIT
# The real-time tests' bounds assume a control loop the rest of the load
# cannot preempt (docs/dev/testing.md); with CI=true this fails without it.
"$ROOT/scripts/realtime-check.sh"

if [ "$quick" -eq 0 ]; then
  # What the container test needs from the network (its tools, the base
  # image, the build stage's packages) downloads while the host compiles:
  # waiting on the mirror costs no CPU. In its own process group, so that
  # a failure here can stop it.
  mkdir -p "$BUILD_DIR"
  setsid "$ROOT/scripts/container-test.sh" --prepare \
    >"$BUILD_DIR/container-prepare.log" 2>&1 &
  prepare_pid=$!
  echo "container: preparing in the background ($BUILD_DIR/container-prepare.log)"
fi

step "format (clang-format, Google style)"
"$ROOT/scripts/check-format.sh"

step "layers: each folder includes only the layers below it (docs/dev/design.md)"
/usr/bin/python3 "$ROOT/scripts/check_layers.py"

step "proto lint (buf, STANDARD rules) and buf breaking against proto/d2delta-v1.binpb"
"$ROOT/scripts/lint-proto.sh"
echo "buf lint: clean"

step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo

step "Python types: mypy --strict on the d2delta package and its examples"
"$ROOT/scripts/check-python-types.sh"

if [ "$quick" -eq 0 ]; then
  # The sanitizer build compiles beside the tests that follow, at nice 10:
  # those spend most of their time waiting on real-time motions and servers
  # (about one core busy of two), and must pass under such load anyway
  # (docs/dev/testing.md, "Proof under load"). Every C++ test but the
  # calibration fit's (the heaviest to compile; they run in the normal
  # build): the CI budget. Without ccache: nothing reuses these objects
  # (docs/dev/testing.md). -g1: line tables are what the sanitizers' reports
  # need (about 10 % less compile time than -g). A unity build (16 sources
  # per compile): the headers of gRPC, protobuf and Ceres are parsed once
  # per batch instead of once per source, 40 % less compile time; the
  # normal build compiles every source alone, so a missing include still
  # shows there. No web HMI: the normal build's bundle is the one tested.
  # (Its own process group, like the container's preparation.)
  D2DELTA_CCACHE=off setsid nice -n 10 bash -c "source '$ROOT/scripts/common.sh' &&
    configure_and_build '$ROOT/build-asan' -DCMAKE_BUILD_TYPE=Debug \
      -DCMAKE_CXX_FLAGS_DEBUG=-g1 -DD2DELTA_SANITIZE=ON \
      -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16 \
      -DD2DELTA_BUILD_BENCHMARKS=OFF -DD2DELTA_BUILD_CALIBRATION_TESTS=OFF \
      -DD2DELTA_BUILD_WEB=OFF" \
    >"$BUILD_DIR/asan-build.log" 2>&1 &
  asan_pid=$!
  echo "build-asan: compiling in the background at nice 10 ($BUILD_DIR/asan-build.log)"
fi

step "C++ tests"
# Skipped tests are listed at the end (SKIP_REGULAR_EXPRESSION: tests/).
(cd "$BUILD_DIR" && ctest --output-on-failure -j"$JOBS")

# The C++ package as users get it: cmake --install into a temporary prefix,
# a project of theirs with find_package(d2delta) (tests/consumer), built
# with d2delta's google.rpc and with its own, run against the installed
# d2deltad.
step "C++ package: install, find_package(d2delta) consumer against a server"
"$ROOT/scripts/consumer-test.sh"

# Its own servers; the package and the tarball of build/ts (the build's
# d2delta_ts_package target): the helpers over Connect and gRPC, the
# examples compiled in a project that installed the tarball.
step "TypeScript client (tests/ts: @d2delta/client, Connect and gRPC, the examples)"
(cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" node --test tests/ts/)

# Its own servers (one with tokens); the bundle of build/web (the build's
# d2delta_web target) and its size gate. With CI=true a missing Chromium,
# bundle or server fails instead of skipping (docs/dev/testing.md).
step "web HMI in a real browser (tests/web: playwright-core, Debian's Chromium)"
(cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" node --test tests/web/)

if [ "$quick" -eq 0 ]; then
  # The whole Python suite once, against the package as users install it:
  # the wheel, in a fresh venv (--quick: build/python, below). The examples
  # it runs import the same package (they run with the venv's python).
  step "Python wheel, installed into a fresh venv, and the Python suite"
  rm -rf "$BUILD_DIR/wheel" "$BUILD_DIR/venv"
  "$PYTHON" -m pip wheel --quiet --no-build-isolation --no-deps \
    -w "$BUILD_DIR/wheel" "$BUILD_DIR/python"
  "$PYTHON" -m venv --system-site-packages "$BUILD_DIR/venv"
  "$BUILD_DIR/venv/bin/python" -m pip install --quiet --no-deps \
    --no-index "$BUILD_DIR"/wheel/d2delta-*.whl
  (cd "$ROOT/tests/python" && D2DELTA_PYTHON_INSTALLED=1 \
    D2DELTA_BUILD_DIR="$BUILD_DIR" "$BUILD_DIR/venv/bin/python" -m pytest -q \
    -rs -p no:cacheprovider .)
else
  step "Python tests (build/python)"
  (cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" "$PYTHON" -m pytest -q -rs \
    tests/python)
fi

# Every code block of the user docs runs, or says why not, against a fresh
# d2deltad on the documented ports in a private network namespace
# (docs/dev/testing.md, "The docs test"; about 45 s); its python blocks import the
# package the Python suite just used (the wheel's venv; --quick: build/python).
step "docs test (scripts/docs_test.py: every block of README.md and docs/*.md)"
docs_python=""
if [ "$quick" -eq 0 ]; then docs_python="$BUILD_DIR/venv"; fi
(cd "$ROOT" && D2DELTA_BUILD_DIR="$BUILD_DIR" D2DELTA_DOCS_PYTHON="$docs_python" \
  "$PYTHON" scripts/docs_test.py)

if [ "$quick" -eq 0 ]; then

  step "C++ tests under AddressSanitizer + UBSan (build-asan: the rest of its build)"
  wait "$asan_pid" || { tail -40 "$BUILD_DIR/asan-build.log" >&2; exit 1; }
  asan_pid=""
  (cd "$ROOT/build-asan" && ctest --output-on-failure -j"$JOBS")

  step "C++ threaded core and runtime tests under ThreadSanitizer (build-tsan)"
  # No gRPC: Debian's gRPC and Abseil are not built for TSan
  # (docs/dev/testing.md). Only the tests that run code on more than one
  # thread: the controller's loop thread against movers, joggers, stoppers
  # and readers, and its allocation test; the runtime layer's hand-overs
  # against a held loop (motion_runtime_test), the stream ticker, the cell
  # store and the calibration job workers. The others step a clock on one
  # thread, where TSan has nothing to find.
  tsan_tests=(controller_threads_test controller_allocation_test
    motion_runtime_test ticker_test cell_store_test calibration_jobs_test)
  # shellcheck disable=SC2046  # linker_args: one argument per line
  cmake -S "$ROOT" -B "$ROOT/build-tsan" "$(ccache_args off)" $(linker_args) \
    -DD2DELTA_TSAN=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
    -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16 >/dev/null
  cmake --build "$ROOT/build-tsan" -j"$JOBS" --target "${tsan_tests[@]}"
  # Only those are built; the others show up as *_NOT_BUILT.
  (cd "$ROOT/build-tsan" &&
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
    ctest --output-on-failure -j"$JOBS" -E "_NOT_BUILT")

  step "load and soak smoke run (d2load, 8 s; docs/dev/performance.md has a long run)"
  "$BUILD_DIR/bin/d2load" --server "$BUILD_DIR/bin/d2deltad" --seconds 8 \
    --clients 6 --watchers 4

  step "benchmark smoke run (ratios are reported, not gated: see docs/dev/performance.md)"
  "$ROOT/scripts/bench.sh" --short

  step "container image, built and run offline (docs/deploy.md)"
  if ! wait "$prepare_pid"; then
    # The test below does the same again and fails properly if it must.
    echo "container: the background preparation failed:" >&2
    tail -20 "$BUILD_DIR/container-prepare.log" >&2
  fi
  prepare_pid=""
  grep "^==>" "$BUILD_DIR/container-prepare.log" || true
  "$ROOT/scripts/container-test.sh"
fi

# Not a step: it takes no time (the table ends with the total).
printf '\n==> [%dm%02ds] all tests passed in %d s\n' \
  $((SECONDS / 60)) $((SECONDS % 60)) $((SECONDS - start))
