#!/usr/bin/env bash
# The magnetic traction's response to a surface ripple against Cowley & Rosensweig's linear
# theory (tests/traction_ripple.h) at 4, 8 and 12.5 spacings per critical wavelength of
# cases/rosensweig_apg512a.toml: the fraction of the magnetic destabilisation the traction keeps,
# which sets how far the discrete onset lies above the theory's (docs/physics.md, "Physical
# spikes"). One JSON line per spacing with the commit and the machine.
#   bash scripts/traction_ripple.sh [BUILD_DIR]     (default build-cpu; about 1 min on 2 cores)
# Writes traction_ripple_cpu_<commit>.jsonl into docs/data/.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
build=${1:-build-cpu}
rev=$(git rev-parse --short=12 HEAD)
[[ -z $(git status --porcelain -- engine kernels io tests) ]] || rev="$rev-dirty"
card="CPU ($(nproc) cores, OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)})"
data=docs/data
out=$data/traction_ripple_cpu_$rev.jsonl
# spacing, ripple amplitude, layer depth (m): a ripple under a spacing, four or more layers
"$build/tests/ferro_traction_ripple" 0.0024 0.001 0.0096 0.00125 0.001 0.0096 0.0008 0.0005 0.0064 |
  python3 -c '
import json, sys
for line in sys.stdin:
    r = json.loads(line)
    r["commit"], r["card"], r["command"] = sys.argv[1], sys.argv[2], "scripts/traction_ripple.sh"
    print(json.dumps(r))' "$rev" "$card" | tee "$out"
