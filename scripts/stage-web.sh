#!/usr/bin/env bash
# Stages the HMI bundle built on the host (build/web, the d2delta_web target)
# into deploy/web-dist/, which deploy/Containerfile copies into the image: the
# image's build stage has no npm of our version (docs/deploy.md).
#   scripts/stage-web.sh    (after cmake --build build --target d2delta_web)
set -euo pipefail
source "$(dirname "$0")/common.sh"
src="$BUILD_DIR/web"
dst="$ROOT/deploy/web-dist"
if [ ! -f "$src/index.html" ]; then
  echo "stage-web: $src/index.html is missing: build the HMI first" \
       "(cmake --build $BUILD_DIR --target d2delta_web)" >&2
  exit 1
fi
find "$dst" -mindepth 1 ! -name README.md -delete
cp -r "$src"/. "$dst"/
echo "stage-web: $(find "$dst" -type f ! -name README.md | wc -l) files from $src"
