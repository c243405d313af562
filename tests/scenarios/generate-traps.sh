#!/usr/bin/env bash
# Regenerates the trap-visibility variants the tests run (scenarios/generate_trap.py).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
gen="$here/../../scenarios/generate_trap.py"
python3 "$gen" --name trap-small --trap-width 0.40 --trap-length 0.45 --target 0.40 0.90 -0.45 --out "$here/trap-small.yaml"
python3 "$gen" --name trap-large --trap-width 0.80 --trap-length 0.90 --target 0.35 0.90 -0.50 --out "$here/trap-large.yaml"
python3 "$gen" --name trap-closed --closed --out "$here/trap-closed.yaml"
# From behind the far edge of the floor panel, by way of an intermediate target.
python3 "$gen" --name trap-far-side-via --start 1.2 -0.8 --via -0.3 -0.6 --out "$here/trap-far-side-via.yaml"
