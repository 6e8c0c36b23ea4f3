#!/usr/bin/env bash
# One device call: issue 15's layer sweep at fine resolution on the GPU (scripts/layer_sweep.py,
# every M/Mc of the issue, both solvers, with and without the ambient pressure, a solve every
# step): a 50 x 50 x 15 mm layer at 1.25 mm (19,200 particles, 12 spacings deep).
#   GIT_REV=<commit> bash scripts/device_layer_sweep.sh     (device tool: carry [".deps"])
# Writes $OUT/layer_sweep.jsonl (kept in docs/data/ as layer_sweep_<card>_<commit>.jsonl) and
# $OUT/layer_sweep.md. SWEEP_K, SWEEP_SOLVERS, SWEEP_AMBIENT narrow it; SWEEP_FORCE=traction
# runs magnetics.force = "traction" instead (no ambient stage: SWEEP_AMBIENT=on alone).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/device_common.sh device_layer_sweep.sh
PYTHONUNBUFFERED=1 python3 scripts/layer_sweep.py --ferro build-dev/ferro --backend cuda \
  --out /tmp/layer_sweep --k ${SWEEP_K:-0 0.5 1 2 3.5 5} --solvers ${SWEEP_SOLVERS:-wcsph dfsph} \
  --ambient ${SWEEP_AMBIENT:-on off} --set fluid.spacing=0.00125 \
  ${SWEEP_FORCE:+--set "magnetics.force=\"$SWEEP_FORCE\""} \
  --set 'domain.max=[0.05,0.05,0.04]' --set 'fluid.block[0].max=[0.05,0.05,0.015]' \
  > "$out/layer_sweep.md" 2> "$out/layer_sweep.log"
rc=$?
python3 - "$card" /tmp/layer_sweep/sweep.jsonl > "$out/layer_sweep.jsonl" <<'PY'
import json, sys
for line in open(sys.argv[2]):
    r = json.loads(line)
    r["card"] = sys.argv[1]
    print(json.dumps(r))
PY
cat "$out/layer_sweep.md"
exit $rc
