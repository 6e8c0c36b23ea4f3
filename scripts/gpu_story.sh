#!/usr/bin/env bash
# The GPU story in resumable parts, each one device call of a few minutes (device tool: carry
# [".deps"]); every part writes JSON lines with the commit and the card, to be kept in docs/data/
# as <part>_<card>_<commit>.jsonl (scripts/gpu_untested.py reads the tests' file as the record of a
# GPU pass). A part that has its file for this commit in docs/data/ is skipped, so after a refused
# or cut-off call the next call runs what is left:
#   GIT_REV=<12-char commit> bash scripts/gpu_story.sh [parts...]
#   parts (default all, in this order):
#     gpu_tests  build and the gpu-labelled tests (scripts/device_gpu_tests.sh)
#     rosensweig_bench  issue 17's benchmark: the case at 0.5 mm from rest until its pattern
#                 settles (scripts/device_rosensweig_bench.sh)
#     sph        ferro bench: the dam break, SPH step, 100k and 1M, supports 2 and 3.5
#     magnetics  ferro bench --magnetics: all-pairs sweeps and the CG solve, 20k and 100k
#     tree       ferro bench --tree: 18k-4M at theta 0.2, 0.25, 0.3, 0.5
#     surface    ferro bench --surface: both surface modes at 100k and 1M
#     layer      the fine layer sweep of issue 15 (scripts/device_layer_sweep.sh; SWEEP_K narrows)
#     layer_traction  the same with magnetics.force = "traction" (both solvers)
#     rosensweig  issue 17's onset sweep of cases/rosensweig_apg512a.toml at 1 mm
#                 (scripts/device_rosensweig.sh; RS_SPACING, RS_B, RS_END change it)
#     accuracy_spikes  `ferro bench accuracy --grid spikes` on magnet_below (as it is) and the
#                 APG512a layer at 1 mm (ACC_SPACING), both modes (scripts/device_accuracy_spikes.sh)
#   ./scripts/gpu_story.sh --todo   (here) lists the parts with no results file for HEAD
# Each part's limit: PART_S seconds (default 420), so one slow part cannot take the call.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
all="gpu_tests rosensweig_bench sph magnetics tree surface layer layer_traction rosensweig accuracy_spikes"
rev=${GIT_REV:-$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)}
# Whether docs/data has part $1's results for this commit (<part>_<card>_<commit>.jsonl, the card
# one word: layer's check must not take layer_traction's file).
have() {
  local f
  for f in docs/data/"$1"_*_"$rev".jsonl; do
    [[ $(basename "$f") =~ ^$1_[a-z0-9]+_$rev\.jsonl$ ]] && return 0
  done
  return 1
}
if [[ ${1:-} == --todo ]]; then
  for p in $all; do
    have "$p" || echo "$p"
  done
  exit 0
fi
out=${OUT:-device-out}
mkdir -p "$out"
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
tag=$(echo "${card:-nogpu}" | tr 'A-Z' 'a-z' | sed -E 's/nvidia //; s/[^a-z0-9]+/_/g; s/^_|_$//g' | cut -d_ -f1)
echo "gpu_story.sh: commit $rev on ${card:-no GPU} (file tag $tag)"
limit=${PART_S:-420}
build() {
  [[ -x build-dev/ferro ]] && return 0
  GIT_REV=$rev FERRO_TARGETS=${FERRO_TARGETS-ferro ferro_gpu_tests} bash scripts/device_build.sh \
    --build-only > "$out/build.log" 2>&1 || {
    tail -40 "$out/build.log"
    return 1
  }
}
# Keeps the bench's JSON lines, adding the card and the commit.
jsonl() {
  python3 -c "
import json, sys
for line in sys.stdin:
    line = line.strip()
    if line.startswith('{'):
        r = json.loads(line); r.setdefault('card', sys.argv[1]); r.setdefault('commit', sys.argv[2])
        print(json.dumps(r))" "$card" "$rev"
}
# One `ferro bench` part: its JSON lines into $f, its log beside them; sets r.
bench_part() {
  local name=$1
  shift
  build && timeout "$limit" build-dev/ferro bench --backend cuda "$@" | tee "$out/$name.log" \
    | jsonl > "$f"
  r=${PIPESTATUS[0]}
}
# One device script's part: build, run SCRIPT under the limit with the extra VAR=value settings,
# and keep the $out/RESULT.jsonl it writes as $f; sets r.
script_part() {
  local result=$1 script=$2
  shift 2
  build && env OUT="$out" GIT_REV="$rev" "$@" timeout "$limit" bash "$script"
  r=$?
  [[ -f $out/$result.jsonl ]] && mv "$out/$result.jsonl" "$f"
}
rc=0
for p in ${*:-$all}; do
  if have "$p"; then
    echo "== $p: done (docs/data has it for $rev)"
    continue
  fi
  echo "== $p"
  t0=$(date +%s)
  f="$out/${p}_${tag}_${rev}.jsonl"
  case $p in
    gpu_tests)
      OUT=$out GIT_REV=$rev PART_S=$limit timeout "$limit" bash scripts/device_gpu_tests.sh
      r=$?
      # A partial pass (the tests cut off) is kept apart: the part stays to do.
      if [[ -f $out/gpu_tests.jsonl ]]; then
        if tail -1 "$out/gpu_tests.jsonl" | grep -q '"complete": true'; then
          mv "$out/gpu_tests.jsonl" "$f"
        else
          mv "$out/gpu_tests.jsonl" "$out/gpu_tests_partial_${tag}_$rev.jsonl"
        fi
      fi
      ;;
    sph) bench_part sph --particles 100000 1000000 --support 2 3.5 --steps 50 ;;
    magnetics) bench_part magnetics --magnetics --particles 20000 100000 --steps 10 ;;
    tree)
      bench_part tree --tree --particles 18490 47096 98568 250000 1000000 4000000 \
        --theta 0.2 0.25 0.3 0.5 --steps 5
      ;;
    surface) bench_part surface --surface --particles 100000 1000000 --steps 5 ;;
    layer) script_part layer_sweep scripts/device_layer_sweep.sh ;;
    layer_traction)
      script_part layer_sweep scripts/device_layer_sweep.sh SWEEP_FORCE=traction SWEEP_AMBIENT=on
      ;;
    rosensweig) script_part rosensweig scripts/device_rosensweig.sh ;;
    rosensweig_bench)  # keeps to its own limit (it stops the run and still reports)
      script_part rosensweig_bench scripts/device_rosensweig_bench.sh RSB_LIMIT=$((limit - 20))
      ;;
    accuracy_spikes) script_part accuracy_spikes scripts/device_accuracy_spikes.sh ;;
    *)
      echo "gpu_story.sh: unknown part '$p' (parts: $all)" >&2
      exit 2
      ;;
  esac
  echo "== $p: exit $r in $(($(date +%s) - t0)) s, $(wc -l < "$f" 2>/dev/null || echo 0) result lines"
  ((r == 0)) || rc=$r
done
exit $rc
