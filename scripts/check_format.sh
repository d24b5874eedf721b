#!/usr/bin/env bash
# Checks that every C++ file in the repository is as clang-format would write
# it (.clang-format: Google style, 100 columns). Prints each file that it
# would change and exits 1 if there is any; --fix rewrites them instead.
# Debian 12's clang-format (14) is the reference: another version may lay
# out a few constructs differently.
#   scripts/check_format.sh [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."
format="$(command -v clang-format-14 || command -v clang-format || true)"
if [ -z "$format" ]; then
  echo "clang-format not found (Debian: apt-get install clang-format)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  "$format" -i "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! "$format" --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "$f: not formatted (scripts/check_format.sh --fix rewrites it)"
    bad=1
  fi
done
exit "$bad"
