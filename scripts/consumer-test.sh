#!/usr/bin/env bash
# The C++ package as a user gets it: installs the build into a temporary
# prefix, builds tests/consumer there with find_package(d2delta) (once with
# d2delta's google.rpc messages, once with the consumer's own), and runs it
# against the installed d2deltad.
#   ./scripts/consumer-test.sh    (after a build of build/)
set -euo pipefail
source "$(dirname "$0")/common.sh"
work="$(mktemp -d)"
trap 'stop_server; rm -rf "$work"' EXIT
prefix="$work/prefix"
cmake --install "$BUILD_DIR" --prefix "$prefix" >/dev/null
# A relocatable package: nothing in it may point back into this tree.
if grep -rl -e "$ROOT" "$prefix/lib/cmake/d2delta"; then
  echo "the installed package config names the source or build tree" >&2
  exit 1
fi
# The licence travels with the package and its config names it.
if ! cmp -s "$ROOT/LICENSE" "$prefix/share/doc/d2delta/LICENSE" ||
   ! grep 'd2delta_LICENSE "Apache-2.0"' "$prefix/lib/cmake/d2delta/d2deltaConfig.cmake" >/dev/null; then
  echo "the installed package lacks share/doc/d2delta/LICENSE or d2delta_LICENSE" >&2
  exit 1
fi
version="$(cat "$ROOT/VERSION")"
D2DELTA_SERVER_BIN="$prefix/bin/d2deltad" start_server
googleapis="$(sed -n 's/^D2DELTA_GOOGLEAPIS_DIR:PATH=//p' "$BUILD_DIR/CMakeCache.txt")"
for variant in ours own; do
  echo "consumer ($variant google.rpc):"
  own=(-DOWN_GOOGLE_RPC=OFF)
  [ "$variant" = own ] && own=(-DOWN_GOOGLE_RPC=ON -DGOOGLEAPIS_DIR="$googleapis")
  cmake -S "$ROOT/tests/consumer" -B "$work/$variant" \
    -DCMAKE_PREFIX_PATH="$prefix" "${own[@]}" "$(ccache_args)" >/dev/null
  cmake --build "$work/$variant" -j"$JOBS" >/dev/null
  if [ "$variant" = own ]; then
    # D2DELTA_GOOGLE_RPC_TARGET honoured: d2delta's copy is not linked and
    # the program defines no google.rpc message (the shared library does).
    if grep -q google_rpc_copy "$work/own/CMakeFiles/consumer.dir/link.txt"; then
      echo "d2delta's google.rpc copy is linked despite D2DELTA_GOOGLE_RPC_TARGET" >&2
      exit 1
    fi
    if nm -C --defined-only "$work/own/consumer" | grep "google::rpc::Status::Status(" >/dev/null; then
      echo "the consumer defines google.rpc.Status itself" >&2
      exit 1
    fi
  fi
  "$work/$variant/consumer" "$SERVER_TARGET" "$version"
done
