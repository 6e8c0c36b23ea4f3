#!/usr/bin/env bash
# One device call: issue 17's spikes family of `ferro bench accuracy` on the GPU, the two spike
# modes of one scene side by side (--grid spikes: the physical mode as the reference, the seed
# mode as the row): magnet_below as it is (1 mm, 18k particles, 0.5 s) and the APG512a layer at
# ACC_SPACING (default 0.001 m, 32,000 particles) over its whole 2 s (the ramp and 1 s at eps 0.2).
#   GIT_REV=<commit> bash scripts/device_accuracy_spikes.sh    (device tool: carry [".deps"])
# Writes $OUT/accuracy_spikes.jsonl (kept in docs/data/ as accuracy_spikes_<card>_<commit>.jsonl) and each
# case's accuracy.md/.csv under $OUT/accuracy_spikes/; a case cut off keeps its finished rows.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/device_common.sh device_accuracy_spikes.sh
mkdir -p "$out/accuracy_spikes"
rc=0
: > "$out/accuracy_spikes.jsonl"
for c in magnet_below rosensweig_apg512a; do
  d=$out/accuracy_spikes/$c
  extra=()
  [[ $c == rosensweig_apg512a ]] && extra=(--set "fluid.spacing=${ACC_SPACING:-0.001}" --end 2.0)
  [[ $c == magnet_below ]] && extra=(--end 0.5)
  timeout "${ACC_LIMIT:-200}" build-dev/ferro bench accuracy "cases/$c.toml" --grid spikes \
    --backend cuda --no-plot --quiet --out "$d" "${extra[@]}" > "$d.log" 2>&1 || rc=$?
  tail -3 "$d.log"
  [[ -f $d/accuracy.csv ]] && python3 scripts/accuracy_jsonl.py "$d" \
    | python3 -c "
import json, sys
for line in sys.stdin:
    r = json.loads(line); r['card'] = sys.argv[1]; r['case'] = sys.argv[2]; print(json.dumps(r))" \
      "$card" "$c" >> "$out/accuracy_spikes.jsonl"
done
exit $rc
