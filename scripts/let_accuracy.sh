#!/usr/bin/env bash
# The far field across MPI ranks with field_method "tree" (locally essential trees) against
# all-pairs on one rank, beside one rank's tree: magnet_below at SPACING (default 1.5 mm), the
# field after the first solve (frame 0). Prints one JSON line per (theta, ranks): the fluid's own
# field's relative RMS error and its worst particle over the largest fluid field (the fluid's
# field = H minus the magnets', from a run with solver "none"). Needs mpiexec and pvpython.
#   FERRO=build/ferro bash scripts/let_accuracy.sh > let_accuracy.jsonl  (kept in docs/data/)
# With --steps: the state two steps into a run instead (the start-up solve can hide what later
# steps show), from MpiMagnetics.SplitTreeIsOneRanksTreeAfterTheFirstSteps on 2 and 3 ranks:
# the far field of the split tree and of one rank's tree against all-pairs, for the run's moments.
#   MPI_TESTS=build/tests/ferro_mpi_tests bash scripts/let_accuracy.sh --steps > let_steps.jsonl
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ferro=${FERRO:-build/ferro}
s=${SPACING:-0.0015}
export OMP_NUM_THREADS=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_ALLOW_RUN_AS_ROOT=1 \
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
if [[ ${1:-} == --steps ]]; then
  rev=${GIT_REV:-$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)}
  for np in ${NPS:-2 3}; do
    out=$(mpiexec -n "$np" "${MPI_TESTS:-build/tests/ferro_mpi_tests}" \
      --gtest_filter=MpiMagnetics.SplitTreeIsOneRanksTreeAfterTheFirstSteps 2>&1 || true)
    grep '^far field relative RMS error' <<<"$out" | head -1 |
      python3 -c "
import json, re, sys
l = sys.stdin.read()
m = re.search(r'split tree ([0-9.e+-]+), one rank.s tree ([0-9.e+-]+) \((\d+) particles', l)
if not m: sys.exit('no result line from the test')
print(json.dumps({'bench': 'let_steps', 'commit': '$rev', 'card': 'cpu',
                  'case': 'cases/magnet_below.toml', 'spacing_m': 0.0015, 'steps': 2, 'theta': 0.5,
                  'ranks': $np, 'split_far_rel_rms': float(m.group(1)),
                  'one_tree_far_rel_rms': float(m.group(2)), 'received_particles': int(m.group(3))}))"
  done
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rev=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
run() {  # ranks out --set...
  local np=$1 out=$2
  shift 2
  mpiexec -n "$np" "$ferro" run cases/magnet_below.toml --set fluid.spacing="$s" \
    --set time.end=0.0001 --set 'output.fields=["H","id"]' --set output.checkpoint_every=0 \
    "$@" --quiet --out "$out" >/dev/null 2>&1
}
run 1 "$work/exact"
run 1 "$work/ext" --set 'magnetics.solver="none"'
for th in ${THETAS:-0.3 0.5}; do
  for np in ${NPS:-1 2 3}; do
    run "$np" "$work/t" --set 'magnetics.field_method="tree"' --set magnetics.theta="$th"
    pvpython - "$work/t" "$work/exact" "$work/ext" "$rev" "$th" "$np" "$s" <<'PY' 2>/dev/null | tail -1
import glob, json, math, sys
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLPUnstructuredGridReader
def load(d):
    fs = sorted(glob.glob(d + "/particles/particles_*.pvtu"))
    r = vtkXMLPUnstructuredGridReader() if fs else vtkXMLUnstructuredGridReader()
    fs = fs or sorted(glob.glob(d + "/particles/particles_*.vtu"))
    r.SetFileName(fs[0]); r.Update(); o = r.GetOutput()
    ids, H = o.GetPointData().GetArray("id"), o.GetPointData().GetArray("H")
    return {int(ids.GetValue(n)): H.GetTuple3(n) for n in range(o.GetNumberOfPoints())}
a, b, e = load(sys.argv[1]), load(sys.argv[2]), load(sys.argv[3])
d2 = sum(math.dist(a[i], b[i]) ** 2 for i in a); f2 = sum(math.dist(b[i], e[i]) ** 2 for i in a)
fmax = max(math.dist(b[i], e[i]) for i in a); dmax = max(math.dist(a[i], b[i]) for i in a)
print(json.dumps({"bench": "let_accuracy", "commit": sys.argv[4], "card": "cpu",
                  "case": "cases/magnet_below.toml", "spacing_m": float(sys.argv[7]),
                  "particles": len(a), "theta": float(sys.argv[5]), "ranks": int(sys.argv[6]),
                  "fluid_field_rel_rms": math.sqrt(d2 / f2), "worst_over_max": dmax / fmax}))
PY
    rm -rf "$work/t"
  done
done
