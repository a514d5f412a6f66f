#!/usr/bin/env bash
# Generates the TypeScript code of d2delta.v1 (protoc-gen-es, target ts) into
# OUT_DIR: d2delta/v1/*_pb.ts and google/rpc/*_pb.ts. The build calls it
# (client/ts/CMakeLists.txt); the output is never committed.
# Our protos import google/rpc/status.proto from Debian's googleapis copy, as
# for scripts/lint-proto.sh: buf runs on a temporary module holding both.
#
#   scripts/gen-ts.sh OUT_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:?usage: $0 OUT_DIR}"
googleapis="${D2DELTA_GOOGLEAPIS_DIR:-/usr/share/gocode/src/github.com/gogo/googleapis}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/d2delta" "$tmp/google/rpc"
# d2delta.v1 only: the config schema is of no use to a browser.
cp -r "$ROOT/proto/d2delta/v1" "$tmp/d2delta/"
cp "$googleapis"/google/rpc/status.proto "$googleapis"/google/rpc/error_details.proto \
  "$tmp/google/rpc/"
printf 'version: v1\n' >"$tmp/buf.yaml"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
# A fresh tree each time: a file of a removed proto must not linger.
rm -rf "$out/d2delta" "$out/google"
(cd "$tmp" && PATH="$ROOT/node_modules/.bin:$PATH" \
  "$ROOT/node_modules/.bin/buf" generate --template "$ROOT/client/ts/buf.gen.yaml" -o "$out")
