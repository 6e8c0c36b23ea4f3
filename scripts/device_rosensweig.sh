#!/usr/bin/env bash
# One device call: issue 17's onset sweep of cases/rosensweig_apg512a.toml on the GPU
# (scripts/rosensweig_sweep.py --mode onset) at RS_SPACING (default 0.001 m: 10 spacings per
# lambda_c, 32,000 particles; 0.0005 is the case's 20 per lambda_c, 256,000), fields RS_B
# (B / Bc of the theory), each held after a 0.05 s ramp until RS_END s.
#   GIT_REV=<commit> bash scripts/device_rosensweig.sh     (device tool: carry [".deps"])
# Writes $OUT/rosensweig.jsonl (kept in docs/data/ as rosensweig_<spacing>_<card>_<commit>.jsonl)
# line by line, with the card, so a run cut off by its limit keeps the fields it finished.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
s=${RS_SPACING:-0.001}
source scripts/device_common.sh "device_rosensweig.sh (spacing $s m)"
PYTHONUNBUFFERED=1 timeout "${RS_LIMIT:-380}" python3 scripts/rosensweig_sweep.py --ferro build-dev/ferro --backend cuda \
  --out "$out/rosensweig" --b ${RS_B:-0.9 1.0 1.05 1.1 1.2 1.3} --end "${RS_END:-0.6}" \
  --set "fluid.spacing=$s" 2> "$out/rosensweig.log" | tee "$out/rosensweig_summary.json"
rc=${PIPESTATUS[0]}
python3 - "$card" "$out/rosensweig/sweep.jsonl" > "$out/rosensweig.jsonl" <<'PY'
import json, sys
for line in open(sys.argv[2]):
    r = json.loads(line)
    r["card"] = sys.argv[1]
    print(json.dumps(r))
PY
rm -rf "$out/rosensweig"/onset_*  # the particle frames: too large to bring back
exit $rc
