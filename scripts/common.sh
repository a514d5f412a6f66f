# Shared by the scripts: repository root, build settings, dependency check.
# Sourced, not run.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${D2DELTA_BUILD_DIR:-$ROOT/build}"
JOBS="${D2DELTA_JOBS:-2}"
PYTHON=/usr/bin/python3  # Debian's, which has grpcio/protobuf/numpy/pytest

step() { printf '\n==> %s\n' "$*"; }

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

# configure_and_build DIR [cmake args...]
configure_and_build() {
  local dir="$1"
  shift
  cmake -S "$ROOT" -B "$dir" "$@" >/dev/null
  cmake --build "$dir" -j"$JOBS"
}
