#!/usr/bin/env bash
# buf lint (STANDARD rules) of proto/. Our protos import google/rpc/status.proto
# from Debian's googleapis copy (see proto/CMakeLists.txt), which buf cannot
# see from proto/: lint a temporary module holding both, with google/ ignored.
set -euo pipefail
source "$(dirname "$0")/common.sh"
googleapis=/usr/share/gocode/src/github.com/gogo/googleapis
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp -r "$ROOT/proto/d2delta" "$tmp/"
mkdir -p "$tmp/google/rpc"
cp "$googleapis"/google/rpc/*.proto "$tmp/google/rpc/"
cat >"$tmp/buf.yaml" <<'YAML'
version: v1
lint:
  use:
    - STANDARD
  ignore:
    - google
YAML
# npx resolves buf from the project's node_modules.
(cd "$tmp" && npx --no-install --prefix "$ROOT" buf lint)
