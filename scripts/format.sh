#!/usr/bin/env bash
# clang-format over the project's C++ sources with the repo's .clang-format.
#   scripts/format.sh          check: list violations, exit 1 if any
#   scripts/format.sh --fix    rewrite the files in place
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run -Werror "${files[@]}" 2> build-format.log; then
  grep -E '^[^ ]+:[0-9]+:[0-9]+: error' build-format.log | cut -d: -f1 | sort | uniq -c | sed 's/^/format: /'
  echo "format: violations above (scripts/format.sh --fix rewrites them)"
  rm -f build-format.log
  exit 1
fi
rm -f build-format.log
echo "format: ${#files[@]} files clean"
