#!/usr/bin/env bash
# Quick start, first command: set up, build, and run the main job on the built-in scenario.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
cd "$root"
exec "$root/deploy/run-scenario.sh" "$@"
