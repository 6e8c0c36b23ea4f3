#!/usr/bin/env bash
# One device call: issue 17's benchmark, cases/rosensweig_apg512a.toml as it is (0.5 mm, 256,000
# particles, eps = 0.2 after its 1 s ramp) on the GPU from rest, read by
# scripts/rosensweig_settle.py: the simulated time at which the mean tip height changes by less than
# 1% per 0.1 s, and the wall time to it (issue 17: at most 10 minutes on one H100); where the time
# went and what set the time step. RSB_END (default 3 s) and RSB_LIMIT (default 540 s) bound the
# run; cut off by the limit, run.json (rewritten every frame) still holds the frames so far.
#   GIT_REV=<commit> bash scripts/device_rosensweig_bench.sh    (device tool: carry [".deps"])
# Writes $OUT/rosensweig_bench.jsonl (kept in docs/data/ as rosensweig_bench_<card>_<commit>.jsonl).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/device_common.sh device_rosensweig_bench.sh
run=$out/rosensweig_bench
timeout "${RSB_LIMIT:-540}" build-dev/ferro run cases/rosensweig_apg512a.toml --backend cuda \
  --out "$run" --overwrite --set "time.end=${RSB_END:-3.0}" ${RSB_SET:-} > "$out/rosensweig_bench.log" 2>&1
rc=$?
tail -5 "$out/rosensweig_bench.log"
python3 scripts/rosensweig_settle.py "$run" | python3 -c "
import json, sys
r = json.loads(sys.stdin.read()); r['card'] = sys.argv[1]; r['exit'] = int(sys.argv[2])
print(json.dumps(r))" "$card" "$rc" | tee "$out/rosensweig_bench.jsonl"
# Keep run.json (the frames and timings); the particle and surface frames are too large.
find "$run" -type f ! -name run.json -delete
exit $rc
