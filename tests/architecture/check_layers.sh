#!/bin/bash
# Fails when a library uses one above it: the project's libraries, lowest first, each of which
# may include and link only itself and those before it. Run over the source tree ROOT:
#   tests/architecture/check_layers.sh ROOT
# It reads every header and source of ROOT/<lib>/include and ROOT/<lib>/src (#include
# "dmu/<x>/...") and each library's CMakeLists.txt (dmu::<x>); tests (<lib>/test) may use any
# library to build their fixtures. Fast DDS and the generated IDL types belong to dds/ alone.
set -u
root=${1:?usage: check_layers.sh ROOT}
layers=(common geometry model planning protocol blackboard agents tasks scenario session report)
position() {
  local i
  for i in "${!layers[@]}"; do [[ ${layers[$i]} == "$1" ]] && { echo "$i"; return; }; done
  echo -1
}
# The lines (numbered) of the calls that make and link the library dmu_<lib> in a CMakeLists.txt
# (an executable beside it, dmu-agent, may link more): dmu_library(<lib> ...) and
# target_link_libraries(dmu_<lib> ...), comments dropped.
library_calls() {
  awk -v lib="$2" '
    { sub(/#.*/, "") }
    depth == 0 && ($0 ~ "dmu_library\\(" lib "[ )]" || $0 ~ "target_link_libraries\\(dmu_" lib "[ )]") { on = 1 }
    on { print NR ":" $0; depth += gsub(/\(/, "("); depth -= gsub(/\)/, ")"); if (depth <= 0) { on = 0; depth = 0 } }
  ' "$1"
}
problems=0
report() {
  echo "$1" >&2
  problems=$((problems + 1))
}
for lib in "${layers[@]}"; do
  own=$(position "$lib")
  [[ -d $root/$lib ]] || { report "$root/$lib: the library '$lib' is missing"; continue; }
  while IFS= read -r file; do
    while IFS=: read -r line text; do
      used=$(sed -E 's/.*#include[[:space:]]*[<"]dmu\/([a-z_]+)\/.*/\1/' <<<"$text")
      at=$(position "$used")
      if ((at < 0)); then
        report "$file:$line: $lib includes dmu/$used/, which is not a library below it (only ${layers[*]:0:own+1})"
      elif ((at > own)); then
        report "$file:$line: $lib includes dmu/$used/, a library above it: $used depends on $lib, not the other way"
      fi
    done < <(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]dmu/' "$file")
    if grep -nE '#[[:space:]]*include[[:space:]]*[<"](fastdds|fastrtps|fastcdr)/' "$file" >/dev/null; then
      report "$file: $lib includes Fast DDS: only dds/ may"
    fi
  done < <(find "$root/$lib/include" "$root/$lib/src" -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.in' \) 2>/dev/null | sort)
  cmake_file=$root/$lib/CMakeLists.txt
  [[ -f $cmake_file ]] || { report "$cmake_file: missing"; continue; }
  while IFS=: read -r line text; do
    for used in $(grep -oE 'dmu::[a-z_]+' <<<"$text" | sed 's/dmu:://'); do
      [[ $used == warnings || $used == "$lib" ]] && continue
      at=$(position "$used")
      if ((at < 0 || at > own)); then
        report "$cmake_file:$line: $lib links dmu::$used, which is not a library below it"
      fi
    done
  done < <(library_calls "$cmake_file" "$lib" | grep -E 'dmu::[a-z_]+')
done
if ((problems > 0)); then
  echo "$problems back edge(s): move the code to the library where it belongs, or the type both need to the lower one" >&2
  exit 1
fi
echo "the libraries depend one way: ${layers[*]}"
