#!/usr/bin/env bash
# Rewrites the golden references (tests/golden/*.csv) from the current code: builds, runs every
# case of cases.txt (or those named) with DMU_GOLDEN_REGENERATE=1, then runs them again as
# tests, so a reference that does not repeat itself is caught here and not in CI.
# Read README.md first: regenerating is for a deliberate behaviour change, never a refactor.
# Usage: tests/golden/regenerate.sh [NAME...]      (NAME as in cases.txt; default: all)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${DMU_BUILD_DIR:-$root/build}
[[ -f $build/CMakeCache.txt ]] || { echo "regenerate: configure first (deploy/build.sh)" >&2; exit 1; }
# The references are CI's bytes: CI builds with deploy/build.sh (Release, no other flags).
type=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")
flags=$(sed -n 's/^CMAKE_CXX_FLAGS:[A-Z]*=//p' "$build/CMakeCache.txt")
if [[ $type != Release || -n $flags ]]; then
  echo "regenerate: $build is a '$type' build with CXX flags '$flags'; the references come" \
    "from CI's build (deploy/build.sh: Release, no extra flags)" >&2
  exit 1
fi
cmake --build "$build" --target dmu_golden_tests --parallel "${DMU_JOBS:-2}"
regex='^Golden\.'
if (($#)); then
  names=()
  for n in "$@"; do
    grep -qE "^${n}[[:space:]]" "$root/tests/golden/cases.txt" ||
      { echo "regenerate: no case '$n' in tests/golden/cases.txt" >&2; exit 1; }
    names+=("${n//-/_}")
  done
  regex="^Golden\.($(IFS='|'; echo "${names[*]}"))\$"
fi
DMU_GOLDEN_REGENERATE=1 ctest --test-dir "$build" -R "$regex" -j"${DMU_JOBS:-2}" --output-on-failure
ctest --test-dir "$build" -R "$regex" -j"${DMU_JOBS:-2}" --output-on-failure
changed=$(git -C "$root" status --short -- 'tests/golden/*.csv')
if [[ -z $changed ]]; then
  echo "regenerate: no reference changed"
else
  echo "$changed"
  echo "regenerate: say in the commit which behaviour changed, and why these references did"
fi
