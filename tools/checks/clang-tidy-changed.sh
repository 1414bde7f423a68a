#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# clang-tidy (.clang-tidy) on the C++ sources a change touches, for CI and before a
# push: the .cpp files added or modified since BASE, plus the .cpp files beside any
# changed .h (same folder and stem). Needs a configured build with
# compile_commands.json (the top-level CMakeLists exports it).
# Usage: tools/checks/clang-tidy-changed.sh [BASE] [BUILD_DIR]
#   BASE       git revision to compare with (default: the merge base with main);
#              `recorded` takes the commit in .ci/tidy-base, where the whole tree was
#              last checked clean (CI uses it, so every file changed since is checked);
#              `all` checks every compiled file (then update .ci/tidy-base)
#   BUILD_DIR  where compile_commands.json is (default: build/release)
# Exit status: 0 clean or nothing to check, 1 findings, 2 usage or set-up error.
set -euo pipefail
cd "$(dirname "$0")/../.."
base=${1:-$(git merge-base HEAD main 2>/dev/null || echo HEAD)}
if [ "$base" = recorded ]; then
  base=$(tr -d '[:space:]' <.ci/tidy-base)
  git cat-file -e "$base^{commit}" 2>/dev/null ||
    { echo "clang-tidy-changed: .ci/tidy-base names no commit of this clone: $base" >&2; exit 2; }
fi
build=${2:-build/release}
# misc-const-correctness needs clang-tidy 15 or later (tools/setup.sh installs 16).
tidy=$(command -v clang-tidy-16 || command -v clang-tidy-15 || true)
[ -n "$tidy" ] || { echo "clang-tidy-changed: clang-tidy 15 or later is not installed (tools/setup.sh)" >&2; exit 2; }
[ -f "$build/compile_commands.json" ] ||
  { echo "clang-tidy-changed: no $build/compile_commands.json (configure first)" >&2; exit 2; }

sources=('src/*.cpp' 'src/*.h' 'include/*.h' 'tests/*.cpp' 'tests/*.h' 'tools/*.cpp')
if [ "$base" = all ]; then
  mapfile -t changed < <(git ls-files -- "${sources[@]}" | grep -v '^tests/fuzz/' || true)
else
  mapfile -t changed < <(git diff --name-only --diff-filter=ACMR "$base" -- "${sources[@]}" |
    grep -v '^tests/fuzz/' || true)
fi
files=()
for f in "${changed[@]}"; do
  case "$f" in
    *.cpp) files+=("$f") ;;
    *.h) [ -f "${f%.h}.cpp" ] && files+=("${f%.h}.cpp") ;;
  esac
done
# Only files the build compiles (compile_commands.json lists them by absolute path).
mapfile -t files < <(printf '%s\n' "${files[@]}" | sort -u |
  while read -r f; do [ -n "$f" ] && grep -q "\"file\": \"$PWD/$f\"" \
    "$build/compile_commands.json" && echo "$f"; done || true)
if [ ${#files[@]} -eq 0 ]; then
  echo "clang-tidy-changed: no compiled C++ file changed since $base"
  exit 0
fi
if [ "$base" = all ]; then
  echo "clang-tidy-changed: all ${#files[@]} compiled files ($(basename "$tidy"))"
else
  echo "clang-tidy-changed: ${#files[@]} file(s) since $(git rev-parse --short "$base") ($(basename "$tidy"))"
fi
# The compile commands are g++'s: clang does not know some of its warning flags, and
# compiler warnings are not this check's business (-Werror builds catch them).
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# Each file gets at most 15 minutes (10-60 s is usual; the glTF reader took over 5
# minutes on a loaded machine): a file clang-tidy does not finish is named as a
# finding, never passed over.
printf '%s\n' "${files[@]}" | xargs -P 2 -I{} sh -c 'timeout 900 "$0" -p "$1" --quiet \
  --extra-arg=-Wno-unknown-warning-option --extra-arg=-Wno-error "$2" 2>/dev/null
  [ $? -eq 124 ] && echo "$2: error: clang-tidy did not finish in 900 s"; exit 0' \
  "$tidy" "$build" {} >"$log" || true
cat "$log"
if grep -Eq '(^|: )error: ' "$log"; then
  echo "clang-tidy-changed: findings above (.clang-tidy says which checks are errors)" >&2
  exit 1
fi
echo "clang-tidy-changed: clean"
