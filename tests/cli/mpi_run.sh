#!/usr/bin/env bash
# CTest mpi_run_resume: `mpirun -np N ferro run` as a user meets it (issue 19). A bad case file
# gives one file:line:col message and exit 2 from every rank; the magnet case with seeds runs on
# 3 ranks (each rank writing its own checkpoint file), is stopped abruptly, and resumes on 2
# ranks from its checkpoint (on one rank too; past a missing part to an older checkpoint, or
# exit 2 when every checkpoint lacks a part); the finished run has
# the frames of an uninterrupted one (particles as one piece a rank under a .pvtu, which
# ParaView reads as the whole fluid), run.json says 2 ranks, completed; `ferro bench` under
# mpirun is refused.
#   mpi_run.sh FERRO SOURCE_DIR WORK_DIR MPIEXEC
set -uo pipefail
ferro=$1 src=$2 work=$3 mpiexec=$4
export OMP_NUM_THREADS=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_ALLOW_RUN_AS_ROOT=1 \
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$work" && mkdir -p "$work"
fail() {
  echo "mpi_run: FAIL: $*"
  exit 1
}
case=$src/cases/magnet_below.toml
sets=(--set fluid.spacing=0.003 --set time.end=0.03 --set output.fps=100
  --set magnetics.field_method="\"tree\""
  --set output.checkpoint_every=0.01 --set spikes.update_interval=0.01)

out=$("$mpiexec" -n 2 "$ferro" run "$case" --set fluid.spacing=-1 --out "$work/bad" 2>&1)
rc=$?
((rc == 2)) || fail "bad case: exit $rc, want 2: $out"
n=$(grep -c "fluid.spacing" <<<"$out")
((n == 1)) || fail "bad case: $n messages naming the key (want 1): $out"
[[ ! -e $work/bad ]] || fail "bad case: wrote $work/bad"
echo "ok: a bad case file: one message, exit 2, nothing written"

"$mpiexec" -n 3 "$ferro" run "$case" "${sets[@]}" --quiet --out "$work/run" \
  --stop-after-steps 700 >/dev/null 2>&1
ls "$work/run/checkpoints"/ckpt_*.h5 >/dev/null 2>&1 || fail "no checkpoint after the stop"
# Per-rank checkpoint files: rank 0's ckpt_N.h5 and a part for each other rank, none gathered.
newest=$(ls "$work/run/checkpoints"/ckpt_??????.h5 | tail -1)
for p in 1 2; do
  [[ -f ${newest%.h5}.part000$p.h5 ]] || fail "no part $p of $(basename "$newest")"
done
ncks=$(ls "$work/run/checkpoints"/ckpt_??????.h5 | wc -l)
((ncks >= 2)) || fail "$ncks checkpoints before the stop (want 2 or more for the fallback below)"
echo "ok: 3 ranks wrote their own checkpoint files"
# A part missing from the newest checkpoint: the resume says so once, falls back to the one
# before (and completes); with a part of every checkpoint gone, no resume: exit 2, one message.
cp -r "$work/run" "$work/lost"
rm "$work/lost/checkpoints/$(basename "${newest%.h5}").part0002.h5"
out=$("$mpiexec" -n 2 "$ferro" run --resume "$work/lost" --quiet 2>&1)
rc=$?
((rc == 0)) || fail "resume past a missing part: exit $rc: $out"
n=$(grep -c "piece 2 of 3 is missing" <<<"$out")
((n == 1)) || fail "missing part: $n messages (want 1): $out"
grep -q "resuming from .*ckpt_" <<<"$out" || fail "missing part: no fallback said: $out"
cp -r "$work/run" "$work/none"
rm "$work/none/checkpoints"/*.part0001.h5
out=$("$mpiexec" -n 3 "$ferro" run --resume "$work/none" --quiet 2>&1)
rc=$?
((rc == 2)) || fail "resume with every checkpoint's part gone: exit $rc, want 2: $out"
[[ $out == *"no readable checkpoint"* ]] || fail "no readable checkpoint: $out"
echo "ok: a missing part: the resume falls back to an older checkpoint, or exits 2"
cp -r "$work/run" "$work/one"
"$ferro" run --resume "$work/one" --quiet 2>/dev/null || fail "resume of 3 ranks' files on one"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['status']=='completed'" \
  "$work/one/run.json" || fail "resume on one rank: not completed"
echo "ok: 3 ranks' checkpoint files resume on one rank"
"$mpiexec" -n 2 "$ferro" run --resume "$work/run" --quiet || fail "resume on 2 ranks"
python3 - "$work/run/run.json" <<'PY' || fail "run.json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["status"] == "completed", j["status"]
assert j["ranks"]["count"] == 2, j["ranks"]
assert j["checkpoints"]["resumed_from_t_s"] > 0, j["checkpoints"]
assert j["spikes"]["seeds_now"] >= 0
PY
frames=$(ls "$work/run/particles"/particles_*.pvtu | wc -l)
((frames == 4)) || fail "$frames particle frames (want 4: t = 0, 0.01, 0.02, 0.03)"
# Frames of 3 ranks before the stop (3 pieces each), of 2 after the resume; none left over.
p3=$(ls "$work/run/particles"/particles_000001_p*.vtu | wc -l)
p2=$(ls "$work/run/particles"/particles_000003_p*.vtu | wc -l)
((p3 == 3 && p2 == 2)) || fail "pieces: $p3 at t = 0.01 (want 3), $p2 at t = 0.03 (want 2)"
if command -v pvpython >/dev/null; then  # ParaView reads the pieces as one data set
  n=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particles']['fluid'])" \
    "$work/run/run.json")
  pvpython "$src/tests/cli/pv_count_points.py" "$work/run/particles.pvd" "$n" velocity H M ||
    fail "ParaView does not read the pieces"
fi
surf=$(ls "$work/run/surface"/surface_*.vtp | wc -l)
((surf == 4)) || fail "$surf surface frames (want 4)"
echo "ok: 3 ranks, stopped, resumed on 2: completed with every frame"

out=$("$mpiexec" -n 2 "$ferro" bench --particles 1000 2>&1)
rc=$?
((rc == 2)) || fail "bench under mpirun: exit $rc, want 2"
[[ $out == *"only \`ferro run\` runs across MPI ranks"* ]] || fail "bench message: $out"
echo "ok: ferro bench under mpirun refused"
