#!/usr/bin/env bash
# Installs the dependencies, builds d2delta and starts d2deltad on the
# simulated backend in the foreground (Ctrl-C stops it cleanly).
#   ./scripts/run.sh                      gRPC on 127.0.0.1:50051, the HMI and
#                                         HTTP/JSON on http://127.0.0.1:8080/,
#                                         state in ./state
#   ./scripts/run.sh --listen 127.0.0.1:0 --log-level debug   (any d2deltad flag;
#                                         --http-listen ADDR moves the HMI)
# Then, in another terminal: build/bin/d2ctl info, build/bin/d2ctl ik 10 -150, ...
# or open the HMI in a browser (docs/hmi.md).
set -euo pipefail
source "$(dirname "$0")/common.sh"
step "dependencies"
ensure_deps
ensure_npm  # the web HMI's build (docs/hmi.md)
step "build ($BUILD_DIR)"
configure_and_build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo
http=(--http-listen 127.0.0.1:8080)
for arg in "$@"; do
  case "$arg" in --http-listen|--http-listen=*|--config|--config=*) http=() ;; esac
done
url="http://127.0.0.1:8080/"
[ ${#http[@]} -eq 0 ] && url="(as configured: see the 'http listening' line)"
step "d2deltad (backend sim; HMI: $url; try: $BUILD_DIR/bin/d2ctl info)"
cd "$ROOT"
exec "$BUILD_DIR/bin/d2deltad" --backend sim --state-dir "$ROOT/state" \
  "${http[@]}" "$@"
