#!/bin/bash
# The layering check must fail on a back edge: a tree of every library, each using the one
# below it, passes; the same tree with one include or one link of a higher library fails,
# naming the file and line.
set -u
check=$(dirname "$0")/check_layers.sh
tree=$(mktemp -d)
trap 'rm -rf "$tree"' EXIT
layers=(common geometry model planning protocol blackboard agents tasks scenario session report)
below=""
for lib in "${layers[@]}"; do
  mkdir -p "$tree/$lib/include/dmu/$lib" "$tree/$lib/src" "$tree/$lib/test"
  {
    echo "#pragma once"
    [[ -n $below ]] && echo "#include \"dmu/$below/$below.hpp\""
  } > "$tree/$lib/include/dmu/$lib/$lib.hpp"
  echo "#include \"dmu/$lib/$lib.hpp\"" > "$tree/$lib/src/$lib.cpp"
  # A test may use any library.
  echo '#include "dmu/report/report.hpp"' > "$tree/$lib/test/test_$lib.cpp"
  {
    echo "dmu_library($lib SOURCES src/$lib.cpp"
    [[ -n $below ]] && echo "  PUBLIC dmu::$below"
    echo "  PRIVATE dmu::warnings)"
    echo "add_executable(tool main.cpp)"
    echo "target_link_libraries(tool PRIVATE dmu::report dmu::dds)  # a program may link anything"
  } > "$tree/$lib/CMakeLists.txt"
  below=$lib
done
fail() {
  echo "FAIL: $1" >&2
  exit 1
}
"$check" "$tree" > /dev/null 2>&1 || fail "a tree that depends one way is refused: $("$check" "$tree" 2>&1)"

cp "$tree/model/src/model.cpp" "$tree/model.cpp.kept"
printf '#include <vector>\n#include "dmu/session/session.hpp"\n' >> "$tree/model/src/model.cpp"
out=$("$check" "$tree" 2>&1) && fail "model including session passes"
grep -q "model/src/model.cpp:3: model includes dmu/session/" <<<"$out" || fail "the message does not name the file and line: $out"
cp "$tree/model.cpp.kept" "$tree/model/src/model.cpp"

printf '#include "dmu/dds/dds_bus.hpp"\n' >> "$tree/agents/include/dmu/agents/agents.hpp"
out=$("$check" "$tree" 2>&1) && fail "agents including dds passes"
grep -q "agents.hpp:3: agents includes dmu/dds/" <<<"$out" || fail "unexpected message: $out"
sed -i '$d' "$tree/agents/include/dmu/agents/agents.hpp"

sed -i 's/PUBLIC dmu::common/PUBLIC dmu::common dmu::tasks/' "$tree/geometry/CMakeLists.txt"
out=$("$check" "$tree" 2>&1) && fail "geometry linking tasks passes"
grep -q "geometry/CMakeLists.txt:2: geometry links dmu::tasks" <<<"$out" || fail "unexpected message: $out"
sed -i 's/ dmu::tasks//' "$tree/geometry/CMakeLists.txt"

printf '#include <fastdds/dds/topic/Topic.hpp>\n' >> "$tree/protocol/src/protocol.cpp"
out=$("$check" "$tree" 2>&1) && fail "protocol including Fast DDS passes"
grep -q "protocol includes Fast DDS" <<<"$out" || fail "unexpected message: $out"

"$check" "$tree" > /dev/null 2>&1 && fail "the Fast DDS include was not found again"
echo "the check refuses every back edge it was shown"
