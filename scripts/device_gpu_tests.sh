#!/usr/bin/env bash
# One device call: build (scripts/device_build.sh --build-only) and run the `gpu`-labelled tests,
# each test's result as a JSON line with the commit and the card.
#   GIT_REV=<commit> bash scripts/device_gpu_tests.sh     (device tool: carry [".deps"])
# Writes $OUT/gpu_tests.jsonl (kept in docs/data/ as gpu_tests_<card>_<commit>.jsonl), the
# build log and ctest's log; exits with ctest's code.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${OUT:-device-out}
[[ $out == /* ]] || out=$PWD/$out  # ctest --output-junit takes a path from its build dir
mkdir -p "$out"
rev=${GIT_REV:-$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)}
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
echo "device_gpu_tests.sh: commit $rev on ${card:-no GPU}"
t0=$(date +%s)
# BUILD_DIR (default build-dev) with SKIP_BUILD=1 dry-runs the loop on a build made elsewhere
# (on a machine without a GPU the gpu tests skip).
bd=${BUILD_DIR:-build-dev}
if [[ -z ${SKIP_BUILD:-} ]]; then
  GIT_REV=$rev FERRO_TARGETS=${FERRO_TARGETS-ferro ferro_gpu_tests} bash scripts/device_build.sh \
    --build-only > "$out/build.log" 2>&1 || {
    tail -40 "$out/build.log"
    exit 1
  }
fi
echo "device_gpu_tests.sh: built in $(($(date +%s) - t0)) s"
# The tests in batches of 8 (4 at a time), each batch's results kept as it ends, so a call cut
# short still records what ran: the tests stop 20 s before PART_S seconds (default 420) from
# the start, the part's limit in scripts/gpu_story.sh (TESTS_S: seconds for the tests instead); the
# last line says how many of the gpu tests ran ("complete": every one; scripts/gpu_untested.py
# takes only a complete file as a GPU pass).
mapfile -t ids < <(ctest --test-dir "$bd" -N -L gpu | sed -n 's/^ *Test *#\([0-9]*\):.*/\1/p')
deadline=$((t0 + ${PART_S:-420} - 20))
[[ -n ${TESTS_S:-} ]] && deadline=$(($(date +%s) + TESTS_S))
: > "$out/gpu_tests.log"
rm -f "$out"/gpu_tests_*.xml
rc=0
for ((k = 0; k < ${#ids[@]}; k += 8)); do
  left=$((deadline - $(date +%s)))
  ((left > 10)) || break
  batch=$(IFS=,; echo "${ids[*]:k:8}")
  timeout "$left" ctest --test-dir "$bd" -I "0,0,0,$batch" --output-on-failure -j4 \
    --output-junit "$out/gpu_tests_$k.xml" >> "$out/gpu_tests.log" 2>&1 || rc=1
done
tail -5 "$out/gpu_tests.log"
python3 - "$out" "$rev" "$card" "${#ids[@]}" > "$out/gpu_tests.jsonl" <<'EOF'
import glob, json, sys, xml.etree.ElementTree as ET
out, rev, card, total = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
ran = 0
for xml in sorted(glob.glob(out + "/gpu_tests_*.xml")):
    try:
        root = ET.parse(xml).getroot()
    except ET.ParseError:
        continue  # a batch cut off mid-write
    for t in root.iter("testcase"):
        status = t.get("status") or ("failed" if t.find("failure") is not None else "run")
        ran += 1
        print(json.dumps({"test": t.get("name"), "status": status,
                          "time_s": float(t.get("time", 0)), "commit": rev, "card": card}))
print(json.dumps({"summary": True, "gpu_tests": total, "ran": ran, "complete": total > 0 and ran == total,
                  "commit": rev, "card": card}))
EOF
python3 -c "
import json, sys, collections
rows = [json.loads(l) for l in open('$out/gpu_tests.jsonl')]
end = rows[-1]
print('device_gpu_tests.sh:', dict(collections.Counter(r['status'] for r in rows[:-1])), 'of',
      end['gpu_tests'], 'gpu tests', '(complete)' if end['complete'] else '(NOT complete)')"
exit $rc
