#!/usr/bin/env bash
# Quick start, second command: set up, build, and run the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh" --tests
DMU_JOBS=${DMU_JOBS:-2} "$root/deploy/build.sh"
ctest --test-dir "$root/build" --output-on-failure -j2 --timeout 300
