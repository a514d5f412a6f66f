#!/usr/bin/env bash
# Installs the dependencies, builds d2delta and starts d2deltad on the
# simulated backend in the foreground (Ctrl-C stops it cleanly).
#   ./scripts/run.sh                      127.0.0.1:50051, state in ./state
#   ./scripts/run.sh --listen 127.0.0.1:0 --log-level debug   (any d2deltad flag)
# Then, in another terminal: build/bin/d2ctl info, build/bin/d2ctl ik 10 -150, ...
set -euo pipefail
source "$(dirname "$0")/common.sh"
step "dependencies"
ensure_deps
step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo
step "d2deltad (backend sim; try: $BUILD_DIR/bin/d2ctl info)"
cd "$ROOT"
exec "$BUILD_DIR/bin/d2deltad" --backend sim --state-dir "$ROOT/state" "$@"
