#!/usr/bin/env bash
# Installs the dependencies, builds d2delta and starts it on the simulated
# backend. Until the gRPC server exists (issue 3), this runs the kinematics
# demo: the paper's reference values, the workspace and the certified circle.
#   ./scripts/run.sh [d2kin arguments]     e.g. ./scripts/run.sh ik 10 -150
set -euo pipefail
source "$(dirname "$0")/common.sh"
step "dependencies"
ensure_deps
step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo
step "d2kin ${*:-demo}"
if [ $# -eq 0 ]; then
  exec "$BUILD_DIR/bin/d2kin" demo
fi
exec "$BUILD_DIR/bin/d2kin" "$@"
