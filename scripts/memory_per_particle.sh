#!/usr/bin/env bash
# The per-particle footprints behind the memory guard (engine/cli/run.cpp,
# estimated_backend_bytes): short runs of cases with and without magnets and the tree, each
# run.json's backend_bytes split into fluid and boundary parts. One JSON line per run.
#   bash scripts/memory_per_particle.sh [BUILD_DIR] [--backend cuda]   (about 1 min on 2 cores)
# Writes memory_per_particle_<cpu|cuda>_COMMIT.jsonl into docs/data/.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
build=${1:-build-cpu}
backend=${3:-cpu}
rev=$(git rev-parse --short=12 HEAD 2>/dev/null || echo "${GIT_REV:-unknown}")
data=docs/data
out=$data/memory_per_particle_${backend}_$rev.jsonl
: > "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
while read -r name args; do
  [[ -z $name || $name == \#* ]] && continue
  # shellcheck disable=SC2086
  "$build/ferro" run "cases/$name.toml" --backend "$backend" $args --set time.end=0.0003 \
    --out "$tmp/run" --overwrite --quiet 2> /dev/null
  python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
print(json.dumps({"case": sys.argv[2], "args": sys.argv[3], "backend": j["backend"],
                  "device": j["device"], "fluid": j["particles"]["fluid"],
                  "boundary": j["particles"]["boundary"], "backend_bytes": j["backend_bytes"],
                  "field_method": j.get("magnetics", {}).get("field_method", ""),
                  "commit": sys.argv[4], "command": "scripts/memory_per_particle.sh"}))' \
    "$tmp/run/run.json" "$name" "$args" "$rev" | tee -a "$out"
done <<'RUNS'
dam_break
droplet
magnet_below --set fluid.spacing=0.002 --set magnetics.field_method="all_pairs"
magnet_below --set fluid.spacing=0.002 --set magnetics.field_method="tree"
RUNS
# Boundary and SPH fluid bytes from the two runs without magnets (two equations, two
# unknowns), then each magnet run's bytes per fluid particle beyond its boundary.
python3 - "$out" <<'PY'
import json, sys
r = [json.loads(l) for l in open(sys.argv[1])]
(f1, b1, y1), (f2, b2, y2) = [(x["fluid"], x["boundary"], x["backend_bytes"]) for x in r[:2]]
b = (y2 * f1 - y1 * f2) / (b2 * f1 - b1 * f2)
f = (y1 - b1 * b) / f1
print(f"boundary sample {b:.1f} B, SPH fluid particle {f:.1f} B")
for x in r[2:]:
    print(f"{x['case']} {x['field_method']}: {(x['backend_bytes'] - x['boundary'] * b) / x['fluid']:.1f} B per fluid particle")
PY
echo "wrote $out"
