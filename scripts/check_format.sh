#!/usr/bin/env bash
# Fails, listing the files, where a tracked C++ file differs from what clang-format makes of it (.clang-format;
# Debian's clang-format 14). Fix with: git ls-files '*.cpp' '*.h' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format > /dev/null || { echo "check_format: clang-format not found (apt install clang-format)"; exit 1; }
mapfile -t files < <(git ls-files '*.cpp' '*.h')
# One process for all files; each difference is reported as "<file>:<line>:<col>: error: code should be ...".
bad=$(clang-format --dry-run -Werror "${files[@]}" 2>&1 | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error:.*/\1/p' | sort -u || true)
if [ -n "$bad" ]; then
  echo "check_format: not formatted (clang-format -i them):"
  echo "$bad" | sed 's/^/  /'
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
