#!/usr/bin/env bash
# mypy --strict over the hand-written d2delta package as staged in
# build/python (next to the generated modules and their .pyi) and over
# client/python/examples; client/python/mypy.ini says what is exempt and
# why. Without mypy it skips, except with CI=true, where it fails.
set -euo pipefail
source "$(dirname "$0")/common.sh"
if ! "$PYTHON" -m mypy --version >/dev/null 2>&1; then
  if [ "${CI:-}" = true ]; then
    echo "mypy is missing (scripts/install-deps.sh: mypy); CI=true fails" >&2
    exit 1
  fi
  echo "mypy is missing (scripts/install-deps.sh): Python types not checked"
  exit 0
fi
config="$ROOT/client/python/mypy.ini"
(cd "$BUILD_DIR/python" && "$PYTHON" -m mypy --config-file "$config" \
  --no-incremental -p d2delta)
(cd "$ROOT" && MYPYPATH="$BUILD_DIR/python" "$PYTHON" -m mypy \
  --config-file "$config" --no-incremental client/python/examples/*.py)
