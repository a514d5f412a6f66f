#!/usr/bin/env bash
# Fails when a C++ or proto file tracked by git is not clang-formatted.
# With --fix, formats them in place instead.
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$ROOT"
mapfile -t files < <(git ls-files -- '*.cc' '*.h' '*.proto' ':!:proto/third_party/*')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
# One clang-format for all of them, $JOBS at a time (a process per file took
# half a minute); the files it complains about are the ones its messages
# ("FILE:LINE:COL: error: code should be clang-formatted") name.
errors=$(printf '%s\0' "${files[@]}" |
  xargs -0 -n 64 -P "$JOBS" clang-format --dry-run -Werror 2>&1 >/dev/null || true)
mapfile -t bad < <(printf '%s\n' "$errors" |
  sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: .*clang-format.*/\1/p' | sort -u)
if [ -n "$errors" ] && [ ${#bad[@]} -eq 0 ]; then
  echo "clang-format failed:" >&2
  printf '%s\n' "$errors" >&2
  exit 1
fi
if [ ${#bad[@]} -gt 0 ]; then
  echo "not clang-formatted (run ./scripts/check-format.sh --fix):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "format: ${#files[@]} files clean"
