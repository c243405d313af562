#!/bin/bash
# Prints the library map of docs/architecture.md from CMake's own graph (cmake --graphviz):
# each library of the project, lowest first, with the project libraries it links directly.
# Usage: docs/library-map.sh [SCRATCH_DIR]  (configures the tree there; nothing is built)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scratch=${1:-$(mktemp -d)}
mkdir -p "$scratch"
cmake -S "$root" -B "$scratch" -DDMU_BUILD_BENCH=OFF --graphviz="$scratch/graph/dmu.dot" > "$scratch/configure.log" 2>&1 ||
  { echo "cmake failed, see $scratch/configure.log" >&2; exit 1; }
dot=$scratch/graph/dmu.dot
# The edges, as CMake comments them: "node1" -> "node0"  // dmu_geometry -> dmu_common
declare -A deps
while IFS= read -r line; do
  if [[ $line =~ //[[:space:]]*(dmu_[a-z_]+)[[:space:]]*-\>[[:space:]]*(dmu_[a-z_]+)[[:space:]]*$ ]]; then
    from=${BASH_REMATCH[1]}
    to=${BASH_REMATCH[2]}
    [[ $to == dmu_warnings || $from == *_tests ]] && continue
    deps[$from]+=" ${to#dmu_}"
  fi
done < "$dot"
layers=(common geometry model planning protocol blackboard agents tasks scenario session report)
others=(dds control verify viewer_model web_server launch spnav msg)
print() {
  local lib=$1 list
  list=$(tr ' ' '\n' <<<"${deps[dmu_$lib]:-}" | sed '/^$/d' | sort -u | tr '\n' ' ')
  list=${list% }
  printf "  %-13s -> %s\n" "$lib" "${list:-(nothing of the project)}"
}
echo "The libraries, lowest first (each links only libraries listed before it):"
for lib in "${layers[@]}"; do print "$lib"; done
echo "Around them (adapters and the programs' libraries):"
for lib in "${others[@]}"; do print "$lib"; done
