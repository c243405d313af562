#!/usr/bin/env bash
# Configures and builds dmu-agents (Release, warnings as errors) into build/.
# Usage: deploy/build.sh [extra cmake -D options]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=${DMU_JOBS:-$(nproc)}
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [[ ! -f "$root/build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$root/build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DDMU_WERROR=ON "$@"
elif (($#)); then
  cmake "$root/build" "$@"
fi
cmake --build "$root/build" --parallel "$jobs"
