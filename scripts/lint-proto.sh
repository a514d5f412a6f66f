#!/usr/bin/env bash
# buf lint (STANDARD rules) of proto/, and buf breaking against the committed
# image of the frozen API, proto/d2delta-v1.binpb (docs/api.md
# "Compatibility"): d2delta.v1 and d2delta.config.v1 change only by adding.
# Our protos import google/rpc/status.proto from Debian's googleapis copy (see
# proto/CMakeLists.txt), which buf cannot see from proto/: both checks run on
# a temporary module holding both, with google/ ignored.
#
#   scripts/lint-proto.sh                 lint and breaking check
#   scripts/lint-proto.sh --update-image  also rewrite the image, after an
#                                         additive change passed the check
set -euo pipefail
source "$(dirname "$0")/common.sh"
update=false
[[ "${1:-}" == "--update-image" ]] && update=true
image="$ROOT/proto/d2delta-v1.binpb"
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
breaking:
  use:
    - FILE
  ignore:
    - google
YAML
# npx resolves buf from the project's node_modules.
buf() { (cd "$tmp" && npx --no-install --prefix "$ROOT" buf "$@"); }
buf lint
if [[ -f "$image" ]]; then
  buf breaking --against "$image"
  echo "proto: no breaking change against proto/d2delta-v1.binpb"
elif ! $update; then
  echo "proto/d2delta-v1.binpb is missing: run $0 --update-image" >&2
  exit 1
fi
if $update; then
  buf build --exclude-source-info -o "$image"
  echo "proto: wrote proto/d2delta-v1.binpb"
fi
