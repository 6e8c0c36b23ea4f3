#!/usr/bin/env bash
# The n = 2 droplet-oscillation sweep (tests/droplet_oscillation.h) behind docs/physics.md: the
# issue's four settings, Wendland 2.5 (cases/droplet.toml), other radii and sigma, a stiffer
# speed of sound, DFSPH, and checks of the support calibration. One JSON line per run with the
# commit and the machine.
#   bash scripts/droplet_sweep.sh [BUILD_DIR]     (default build-cpu; about 25 min on 2 cores)
# Writes droplet_oscillation_cpu_<commit>.jsonl into docs/data/.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
build=${1:-build-cpu}
rev=$(git rev-parse --short=12 HEAD)
[[ -z $(git status --porcelain -- engine kernels io tests) ]] || rev="$rev-dirty"
card="CPU ($(nproc) cores, OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)})"
data=docs/data
out=$data/droplet_oscillation_cpu_$rev.jsonl
: > "$out"
while read -r args; do
  [[ -z $args || $args == \#* ]] && continue
  line=$("$build/tests/ferro_droplet_sweep" $args 2>/dev/null | sed -n 's/^json: //p')
  [[ -n $line ]] || line="{\"args\": \"$args\", \"failed\": \"no output\"}"
  python3 -c 'import json,sys; r=json.loads(sys.argv[1]); r["commit"]=sys.argv[2]; r["card"]=sys.argv[3]; r["command"]="scripts/droplet_sweep.sh ("+sys.argv[4]+")"; print(json.dumps(r))' \
    "$line" "$rev" "$card" "$args" | tee -a "$out"
done <<'RUNS'
# kernel support [radius_spacings sigma solver max_density_error]
cubic 2
cubic 3
wendland 2
wendland 3
wendland 2.5
cubic 2 6
cubic 2 11
cubic 2 8 0.2912
cubic 2 8 0.0728 wcsph 0.0025
cubic 3 8 0.0728 wcsph 0.0025
cubic 2 8 0.0728 dfsph
cubic 3 8 0.0728 dfsph
# checks of the support calibration (engine/simulation.cpp, surface_tension_support_factor) on
# drops it was not fitted on: other radii, 4 sigma, supports between its nodes
cubic 2.5
cubic 2.75
wendland 2.75
cubic 3 6
wendland 3 6
wendland 2.5 6
cubic 3 8 0.2912
RUNS
echo "wrote $out"
