#!/usr/bin/env bash
# One device call for the fast-field work (issue 6): build, the gpu-label tests, the tree
# benchmark (size curve, opening angles, leaf sizes), magnet_below at 250k with each field
# method, and the surface benchmark. Each part has its own time limit so one slow part cannot
# take the call; logs go to $OUT.
#   GIT_REV=<commit> bash scripts/device_issue6.sh [parts...]
#   parts: tests tree leaf base prof ncu sweep blk mb acc surf
#   env: TESTS_R (test name regex), TESTS_S TREE_S ACC_S (limits, s), THETAS, TREE_SIZES, LEAF,
#        BASE_THETAS, MB_THETA, MB_METHODS ("tree all_pairs"), ACC_END (simulated s),
#        ACC_GRID (default | quick | FILE), NCU_K (kernel regex, mangled names), LEAVES,
#        LEAF_SIZES, LEAF_THETAS (the leaf part's grid)
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${OUT:-device-out}
mkdir -p "$out"
parts=${*:-"tests tree leaf mb surf"}
# A baseline tree (git archive of an older commit in .old/, carried) builds beside this one.
[[ -d .old ]] && ln -sfn ../.deps .old/.deps && (cd .old && bash scripts/device_build.sh --build-only >/tmp/build_old.log 2>&1) &
bash scripts/device_build.sh --build-only >"$out/build.log" 2>&1 || {
  tail -40 "$out/build.log"
  exit 1
}
wait
nvidia-smi -L
for p in $parts; do
  case $p in
    tests)
      timeout ${TESTS_S:-120} ctest --test-dir build-dev -L gpu -R "${TESTS_R:-.}" --output-on-failure -j2 >"$out/gpu_tests.log" 2>&1
      grep -E "tests passed|Failed|FAILED|cpu vs cuda|tree cpu" "$out/gpu_tests.log" | tail -20
      ;;
    tree)
      FERRO_TREE_LEAF=${LEAF:-32} timeout ${TREE_S:-170} build-dev/ferro bench --tree --backend cuda \
        --particles ${TREE_SIZES:-20000 50000 100000 250000 500000 1000000 2000000 4000000} --theta ${THETAS:-0.2 0.3 0.5} \
        --steps 5 2>&1 | tee "$out/tree.txt" | grep -v '^{'
      ;;
    leaf)
      for L in ${LEAVES:-16 64}; do
        FERRO_TREE_LEAF=$L timeout 60 build-dev/ferro bench --tree --backend cuda \
          --particles ${LEAF_SIZES:-1000000} --theta ${LEAF_THETAS:-0.3} --steps 5 2>&1 |
          grep '^cuda' | sed "s/^/leaf $L /"
      done | tee "$out/leaf.txt"
      ;;
    base)
      [[ -x .old/build-dev/ferro ]] || tail -20 /tmp/build_old.log
      # The same card, the baseline build (.old): the tree at 1M.
      FERRO_TREE_LEAF=${LEAF:-32} timeout 60 .old/build-dev/ferro bench --tree --backend cuda \
        --particles 1000000 --theta ${BASE_THETAS:-0.2 0.3} --steps 5 2>&1 | grep -v '^{' |
        sed 's/^/base /' | tee "$out/base.txt"
      ;;
    prof)
      # Where the time of a build, a field sweep and a force sweep goes, per kernel (1M, 0.3).
      FERRO_KERNEL_TIMES=1 timeout 60 build-dev/ferro bench --tree --backend cuda \
        --particles 1000000 --theta 0.3 --steps 5 2>&1 | grep -v '^{' | tee "$out/prof.txt" |
        head -24
      ;;
    ncu)
      # Hardware counters of the first field sweep at 1M, theta 0.3, staged (the default) and
      # unstaged (FERRO_TREE_SWEEP); Nsight Compute, clocks left alone as METHOD.md asks.
      for mode in stage unstaged; do
        FERRO_TREE_SWEEP=$mode timeout 120 ncu --clock-control none --kernel-name-base mangled \
          -k "regex:${NCU_K:-tree_sweep.*FieldSweepOp}" -c 1 --section SpeedOfLight \
          --section Occupancy --section LaunchStats --section WarpStateStats \
          --section SchedulerStats --section MemoryWorkloadAnalysis \
          --section ComputeWorkloadAnalysis \
          build-dev/ferro bench --tree --backend cuda --particles 1000000 --theta 0.3 --steps 1 \
          >"$out/ncu_$mode.txt" 2>&1
        grep -E "Duration|Throughput|Registers|Achieved Occupancy|Warp Cycles Per Issued|Issued Ipc|Hit Rate|Block Limit|Theoretical Occ|Shared Memory Config" \
          "$out/ncu_$mode.txt" | sed "s/^/$mode /" | head -32
      done
      ;;
    sweep)
      # The sweep's variants (FERRO_TREE_SWEEP) at 1M, theta 0.3: staged (default), unstaged,
      # and far / near only (their errors are meaningless: timing only).
      for mode in stage unstaged far near; do
        FERRO_TREE_SWEEP=$mode timeout 40 build-dev/ferro bench --tree --backend cuda \
          --particles 1000000 --theta ${SWEEP_THETA:-0.3} --steps 5 2>&1 | grep '^cuda' | sed "s/^/$mode /"
      done | tee "$out/sweep.txt"
      ;;
    blk)
      # CUDA block size (FERRO_CUDA_BLOCK) at 1M, theta 0.3.
      for B in 128 512; do
        FERRO_CUDA_BLOCK=$B timeout 40 build-dev/ferro bench --tree --backend cuda \
          --particles 1000000 --theta 0.3 --steps 5 2>&1 | grep '^cuda' | sed "s/^/block $B /"
      done | tee "$out/blk.txt"
      ;;
    mb)
      for fm in ${MB_METHODS:-tree all_pairs}; do
        FERRO_TREE_LEAF=${LEAF:-32} timeout 60 build-dev/ferro run cases/magnet_below.toml \
          --backend cuda --out "/tmp/mb_$fm" --overwrite --quiet --set fluid.spacing=0.00042 \
          --set time.end=0.0003 --set output.checkpoint_every=0 \
          --set magnetics.field_method="\"$fm\"" --set magnetics.theta=${MB_THETA:-0.3}
        cp "/tmp/mb_$fm/run.json" "$out/mb_$fm.json"
        python3 -c "
import json; j=json.load(open('/tmp/mb_$fm/run.json'))
print('$fm', j['status'], j['particles']['fluid'], 'fluid', j['steps'], 'steps', round(j['wall_s'],2), 's')
print({s['name']: round(1e3*s['seconds']/max(1,s['calls']),3) for s in j['stages']})"
      done
      ;;
    acc)
      timeout ${ACC_S:-240} build-dev/ferro bench accuracy cases/magnet_below.toml --backend cuda \
        --end ${ACC_END:-0.02} --grid ${ACC_GRID:-default} --out "$out/acc" --no-plot 2>&1 |
        grep -v "^accuracy: .*running" | tail -12
      ;;
    surf)
      timeout 60 build-dev/ferro bench --surface --backend cuda --particles 1000000 --steps 5 2>&1 |
        grep -v '^{' | tee "$out/surface.txt"
      ;;
  esac
done
