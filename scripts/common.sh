# Shared by the scripts: repository root, build settings, dependency check.
# Sourced, not run.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${D2DELTA_BUILD_DIR:-$ROOT/build}"
JOBS="${D2DELTA_JOBS:-2}"
PYTHON=/usr/bin/python3  # Debian's, which has grpcio/protobuf/numpy/pytest

# A step's header, with the time since the script started (the CI budget is
# per step in docs/dev/testing.md). Each step's name and start are kept for
# step_table.
STEP_NAMES=()
STEP_STARTS=()
step() {
  printf '\n==> [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"
  STEP_NAMES+=("$*")
  STEP_STARTS+=("$SECONDS")
}
# step_table: how long each step took (up to now), as a table; the last row
# is the total. scripts/test.sh prints it at the end, failed or not.
step_table() {
  local n=${#STEP_NAMES[@]} i end took
  [ "$n" -gt 0 ] || return 0
  printf '\n%-78s %9s\n' "step" "time"
  for ((i = 0; i < n; i++)); do
    if ((i + 1 < n)); then end=${STEP_STARTS[i + 1]}; else end=$SECONDS; fi
    took=$((end - STEP_STARTS[i]))
    printf '%-78.78s %5dm%02ds\n' "${STEP_NAMES[i]}" $((took / 60)) $((took % 60))
  done
  printf '%-78s %5dm%02ds\n' "total" $((SECONDS / 60)) $((SECONDS % 60))
}

ensure_deps() {
  if [ "$(id -u)" -eq 0 ]; then
    "$ROOT/scripts/install-deps.sh"
  else
    "$ROOT/scripts/install-deps.sh" || {
      echo "run ./scripts/install-deps.sh as root first" >&2
      exit 1
    }
  fi
}

# ccache, when installed, for the builds of build/ (the sanitizer builds
# turn it off: scripts/test.sh): a rebuild of an unchanged file is
# a cache hit, and the container's build stage (deploy/Containerfile) mounts
# the same cache, so the image's compile reuses the host build's objects.
# Hits across the two trees need paths relative to the source root
# (BASEDIR), the working directory left out of the key (NOHASHDIR; only the
# debug info's compilation directory differs), the compiler compared by
# content (the container's g++ is the same Debian package) and the locale
# left out (LANG is hashed by default, and the container sets none).
CCACHE_DIR="${D2DELTA_CCACHE_DIR:-/var/tmp/d2delta-ccache}"
export CCACHE_DIR CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=true \
  CCACHE_COMPILERCHECK=content CCACHE_SLOPPINESS=locale CCACHE_MAXSIZE=4G
# ccache_args [on|off]: the cmake argument that turns the cache on or off
# (off also clears a launcher an earlier configure of the tree set).
ccache_args() {
  if [ "${1:-on}" = on ] && command -v ccache >/dev/null 2>&1; then
    echo "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
  else
    echo "-DCMAKE_CXX_COMPILER_LAUNCHER="
  fi
}

# linker_args: the cmake arguments that link with mold when it is installed
# (scripts/install-deps.sh installs it): it links our test binaries, each
# of which carries the server's debug information, several times faster than
# GNU ld (docs/dev/testing.md). Printed one per line, for unquoted use.
linker_args() {
  if command -v mold >/dev/null 2>&1; then
    echo "-DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=mold"
    echo "-DCMAKE_SHARED_LINKER_FLAGS=-fuse-ld=mold"
  fi
}

# configure_and_build DIR [cmake args...]   (D2DELTA_CCACHE=off: no cache)
configure_and_build() {
  local dir="$1"
  shift
  # shellcheck disable=SC2046  # linker_args: one argument per line
  cmake -S "$ROOT" -B "$dir" "$(ccache_args "${D2DELTA_CCACHE:-on}")" \
    $(linker_args) "$@" >/dev/null
  cmake --build "$dir" -j"$JOBS"
}

# npm packages of package-lock.json (buf; for the TypeScript client and the
# web HMI protoc-gen-es, @bufbuild/protobuf, @connectrpc/connect(-web, -node),
# esbuild, typescript, @types/node, uplot, playwright-core) into node_modules; skipped when
# the lock file has not changed since.
ensure_npm() {
  local stamp="$ROOT/node_modules/.d2delta-lock"
  if [ -f "$stamp" ] && cmp -s "$stamp" "$ROOT/package-lock.json"; then
    return 0
  fi
  (cd "$ROOT" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$ROOT/package-lock.json" "$stamp"
}

# start_server [d2deltad args...]: starts build/bin/d2deltad (or
# $D2DELTA_SERVER_BIN) on a free loopback port; sets SERVER_PID and
# SERVER_TARGET. stop_server ends it.
start_server() {
  local out
  out="$(mktemp)"
  SERVER_STATE="$(mktemp -d)"
  "${D2DELTA_SERVER_BIN:-$BUILD_DIR/bin/d2deltad}" --listen 127.0.0.1:0 \
    --state-dir "$SERVER_STATE" \
    "$@" >"$out" 2>"$out.err" &
  SERVER_PID=$!
  for _ in $(seq 100); do
    if grep -q "listening on" "$out"; then break; fi
    sleep 0.05
  done
  SERVER_TARGET="$(awk '/listening on/ {print $4}' "$out")"
  if [ -z "$SERVER_TARGET" ]; then
    echo "d2deltad did not start:" >&2
    cat "$out.err" >&2
    return 1
  fi
}

stop_server() {
  if [ -n "${SERVER_PID:-}" ]; then
    kill -TERM "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
    SERVER_PID=""
  fi
}
