#!/usr/bin/env bash
# One device call: build (scripts/device_build.sh --build-only) and run the `gpu`-labelled tests,
# each test's result as a JSON line with the commit and the card.
#   GIT_REV=<commit> bash scripts/device_gpu_tests.sh     (device tool: carry [".deps"])
# Writes $OUT/gpu_tests.jsonl (kept in docs/data/ as gpu_tests_<card>_<commit>.jsonl), the
# build log and ctest's log; exits with ctest's code.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${OUT:-device-out}
mkdir -p "$out"
rev=${GIT_REV:-$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)}
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
echo "device_gpu_tests.sh: commit $rev on ${card:-no GPU}"
t0=$(date +%s)
GIT_REV=$rev FERRO_TARGETS=${FERRO_TARGETS-ferro ferro_gpu_tests} bash scripts/device_build.sh --build-only > "$out/build.log" 2>&1 || {
  tail -40 "$out/build.log"
  exit 1
}
echo "device_gpu_tests.sh: built in $(($(date +%s) - t0)) s"
ctest --test-dir build-dev -L gpu --output-on-failure -j4 --output-junit "$PWD/$out/gpu_tests.xml" \
  > "$out/gpu_tests.log" 2>&1
rc=$?
tail -5 "$out/gpu_tests.log"
python3 - "$out/gpu_tests.xml" "$rev" "$card" > "$out/gpu_tests.jsonl" <<'EOF'
import json, sys, xml.etree.ElementTree as ET
xml, rev, card = sys.argv[1:4]
for t in ET.parse(xml).getroot().iter("testcase"):
    status = t.get("status") or ("failed" if t.find("failure") is not None else "run")
    print(json.dumps({"test": t.get("name"), "status": status, "time_s": float(t.get("time", 0)),
                      "commit": rev, "card": card}))
EOF
python3 -c "
import json, sys, collections
rows = [json.loads(l) for l in open('$out/gpu_tests.jsonl')]
print('device_gpu_tests.sh:', dict(collections.Counter(r['status'] for r in rows)), 'of', len(rows), 'gpu tests')"
exit $rc
