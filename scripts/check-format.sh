#!/bin/sh
# Fails when a tracked C++ file differs from the project's .clang-format (clang-format 14, the
# Debian 12 one). Fix with: git ls-files '*.cpp' '*.h' | xargs clang-format-14 -i
set -eu
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format || true)
if [ -z "$format" ]; then
  echo "check-format: clang-format-14 not found (scripts/install-deps.sh --ci installs it)" >&2
  exit 1
fi
case "$("$format" --version)" in
  *" 14."*) ;;
  *) echo "check-format: $format is not version 14; other versions format differently" >&2; exit 1 ;;
esac
git ls-files -z '*.cpp' '*.h' '*.hpp' '*.cc' | xargs -0 "$format" --dry-run -Werror
echo "check-format: $(git ls-files '*.cpp' '*.h' '*.hpp' '*.cc' | wc -l) files clean"
