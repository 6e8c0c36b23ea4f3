#!/usr/bin/env bash
# The surface energy that the ambient-pressure stage carries (docs/physics.md, "Ambient pressure
# on the free surface"): n = 2 droplet oscillations (tests/droplet_oscillation.h) with no surface
# tension and only fluid.ambient_pressure, and with both. The period gives the effective sigma,
# sigma_eff = expected_sigma (T_Rayleigh / T)^2. Two runs at a time, one thread each.
#   bash scripts/ambient_surface_energy.sh [BUILD_DIR]   (default build-cpu; ~15 min on 2 cores)
# Writes ambient_surface_energy_cpu_COMMIT.jsonl into docs/data/.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
build=${1:-build-cpu}
rev=$(git rev-parse --short=12 HEAD)
[[ -z $(git status --porcelain -- engine kernels io tests) ]] || rev="$rev-dirty"
card="CPU ($(nproc) cores, 2 runs of OMP_NUM_THREADS=1)"
data=docs/data
out=$data/ambient_surface_energy_cpu_$rev.jsonl
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() {  # args -> one JSON line in $tmp/<n>
  local line
  line=$(OMP_NUM_THREADS=1 "$build/tests/ferro_droplet_sweep" $2 2>/dev/null | sed -n 's/^json: //p')
  [[ -n $line ]] || line="{\"args\": \"$2\", \"failed\": \"no output\"}"
  python3 -c '
import json, sys
r = json.loads(sys.argv[1]); r.update(commit=sys.argv[2], card=sys.argv[3],
    command="scripts/ambient_surface_energy.sh (" + sys.argv[4] + ")")
if "period_s" in r:
    r["sigma_eff"] = round(r["expected_sigma"] * (r["rayleigh_lamb_s"] / r["period_s"]) ** 2, 5)
print(json.dumps(r))' "$line" "$rev" "$card" "$2" > "$tmp/$1"
}
n=0
while read -r args; do
  [[ -z $args || $args == \#* ]] && continue
  run $n "$args" &
  n=$((n + 1))
  ((n % 2 == 0)) && wait
done <<'RUNS'
# kernel support radius_spacings sigma solver max_density_error ambient_pa expected_sigma
# (spacing 0.5 mm; expected_sigma only centres the fit's search, +-50% in frequency)
cubic 2 8 0 wcsph 0 100 0.025
cubic 2 8 0 wcsph 0 400 0.1
cubic 2 6 0 wcsph 0 100 0.025
cubic 3 8 0 wcsph 0 100 0.025
wendland 3 8 0 wcsph 0 100 0.025
cubic 2 8 0.0728 wcsph 0 100 0.0978
RUNS
wait
cat "$tmp"/* | tee "$out"
echo "wrote $out"
