#!/usr/bin/env bash
# Fails when a C++ file differs from what clang-format (.clang-format: Google style, 100
# columns) makes of it. With --fix, reformats the files in place instead.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run --Werror "${files[@]}" 2> /tmp/fsdvln-format.$$; then
  grep -m 20 "error:" /tmp/fsdvln-format.$$ || true
  rm -f /tmp/fsdvln-format.$$
  echo "check-format: files above differ from clang-format; run scripts/check-format.sh --fix" >&2
  exit 1
fi
rm -f /tmp/fsdvln-format.$$
# clang-format cannot break a long string literal or URL: those lines are checked here.
long=$(awk 'length > 100 { print FILENAME ":" FNR }' "${files[@]}")
if [ -n "$long" ]; then
  echo "$long" | head -20
  echo "check-format: the lines above exceed 100 columns" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
