#!/usr/bin/env bash
# Quick start, second command: set up, build, and run the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh" --tests
DMU_JOBS=${DMU_JOBS:-2} "$root/deploy/build.sh"
# As root the multi-host fault tests can make network namespaces: then they must, not skip.
if [[ $(id -u) -eq 0 ]]; then export DMU_REQUIRE_NETNS=1; fi
ctest --test-dir "$root/build" --output-on-failure -j2 --timeout 300
