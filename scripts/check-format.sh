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
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "not clang-formatted (run ./scripts/check-format.sh --fix):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "format: ${#files[@]} files clean"
