#!/usr/bin/env bash
# Regenerates the trap-visibility variants the tests run (scenarios/generate_trap.py).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
gen="$here/../../scenarios/generate_trap.py"
python3 "$gen" --name trap-small --trap-width 0.40 --trap-length 0.45 --target 0.40 0.90 -0.45 --out "$here/trap-small.yaml"
python3 "$gen" --name trap-large --trap-width 0.80 --trap-length 0.90 --target 0.35 0.90 -0.50 --out "$here/trap-large.yaml"
python3 "$gen" --name trap-closed --closed --guide off --out "$here/trap-closed.yaml"
# From behind the far edge of the floor panel, by way of an intermediate target.
python3 "$gen" --name trap-far-side-via --start 1.2 -0.8 --via -0.3 -0.6 --out "$here/trap-far-side-via.yaml"
# A small cube over the element (a bracket over the connector), 2-20 mm, its underside 1-10 mm
# above it: the element is hidden from everywhere. Random variants, seeded: the target, the
# start, the clutter and the cube differ.
python3 - "$gen" "$here" <<'PY'
import random, subprocess, sys
gen, here = sys.argv[1], sys.argv[2]
rng = random.Random(14)
for k in range(4):
    target = [round(rng.uniform(0.20, 0.40), 3), round(rng.uniform(0.65, 0.95), 3), round(rng.uniform(-0.50, -0.40), 3)]
    start = [round(rng.uniform(-1.4, 1.4), 2), rng.choice([-0.9, 2.0])]
    size, offset = round(rng.uniform(0.002, 0.02), 4), round(rng.uniform(0.001, 0.01), 4)
    subprocess.run(["python3", gen, "--name", "trap-occluded-%d" % k, "--seed", str(rng.randrange(1000)),
                    "--target", *map(str, target), "--start", *map(str, start),
                    "--occluder", str(size), str(offset), "--guide", "off", "--out", "%s/trap-occluded-%d.yaml" % (here, k)],
                   check=True)
PY
