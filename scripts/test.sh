#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite.
#   ./scripts/test.sh          everything CI runs (format, C++ tests, the
#                              sanitizer build and its tests, a benchmark smoke
#                              run with the ratio report)
#   ./scripts/test.sh --quick  inner loop: format, build, C++ tests only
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

step "format (clang-format, Google style)"
"$ROOT/scripts/check-format.sh"

step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo

step "C++ tests"
(cd "$BUILD_DIR" && ctest --output-on-failure -j"$JOBS")

if [ "$quick" -eq 0 ]; then
  step "C++ tests under AddressSanitizer + UBSan (build-asan)"
  configure_and_build "$ROOT/build-asan" -DCMAKE_BUILD_TYPE=Debug \
    -DD2DELTA_SANITIZE=ON -DD2DELTA_BUILD_BENCHMARKS=OFF
  (cd "$ROOT/build-asan" && ctest --output-on-failure -j"$JOBS")

  step "benchmark smoke run (ratios are reported, not gated: see docs/performance.md)"
  "$ROOT/scripts/bench.sh" --short
fi

step "all tests passed in $((SECONDS - start)) s"
