#!/usr/bin/env bash
# One device call: build, gpu-labelled tests, the benchmark, a CUDA run of the default case.
# Usage on the device (via the device tool, carrying .deps): bash scripts/device_run.sh
# Logs go to $OUT (or ./device-out).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${OUT:-device-out}
mkdir -p "$out"
nvidia-smi --query-gpu=name,memory.total,clocks.max.sm --format=csv | tee "$out/gpu.txt"
bash scripts/device_build.sh --build-only > "$out/build.log" 2>&1 || { tail -40 "$out/build.log"; exit 1; }
echo "== gpu tests"
ctest --test-dir build-dev -L gpu --output-on-failure 2>&1 | tee "$out/gpu_tests.log" | tail -4
build-dev/tests/ferro_gpu_tests 2>&1 | grep -E "cpu vs cuda|max relative|OK|FAIL" | tee -a "$out/gpu_tests.log"
echo "== default case on cuda"
build-dev/ferro run --backend cuda --out /tmp/ferro-default --overwrite --quiet --set time.end=0.2 \
  && python3 -c "import json; j=json.load(open('/tmp/ferro-default/run.json')); print(j['backend'], j['device'], j['steps'], 'steps', round(j['wall_s'],2), 's')"
echo "== bench"
[ -n "${SKIP_SPH_BENCH:-}" ] || build-dev/ferro bench --backend cuda --particles ${BENCH_N:-100000 1000000} --support 2 3.5 \
  --steps ${BENCH_STEPS:-50} 2>&1 | tee "$out/bench_cuda.log"
echo "== magnetics bench (all-pairs sweeps, CG solve)"
build-dev/ferro bench --magnetics --backend cuda --particles ${MAG_N:-20000 100000} \
  --steps ${MAG_STEPS:-10} 2>&1 | tee "$out/bench_magnetics.log"
if [ -n "${MAG_SHAPES:-}" ]; then  # tile shapes of the all-pairs kernel, BxT
  for s in $MAG_SHAPES; do
    echo "-- FERRO_ALLPAIRS=$s"
    FERRO_ALLPAIRS=$s build-dev/ferro bench --magnetics --backend cuda --particles ${MAG_SHAPE_N:-100000} \
      --steps 5 2>&1 | grep '^{' | tee -a "$out/bench_magnetics_shapes.log"
  done
fi
if [ -n "${MAG_CASE:-}" ]; then  # a magnet case end to end on cuda
  echo "== $MAG_CASE on cuda"
  build-dev/ferro run "$MAG_CASE" --backend cuda --out /tmp/ferro-mag --overwrite --quiet \
    ${MAG_SET:-} && python3 -c "
import json; j=json.load(open('/tmp/ferro-mag/run.json'))
print(j['status'], j['backend'], j['device'], j['steps'], 'steps', round(j['wall_s'],2), 's')
print({s['name']: round(1e3*s['seconds']/max(1,s['calls']),3) for s in j['stages']})
m=j['magnetics']; print({k: m[k] for k in ['solves','total_iterations','unconverged_solves','max_residual']})"
  # The whole run comes back as one tarball when small (pictures are rendered on the CPU side).
  cp /tmp/ferro-mag/run.json "$out/mag_run.json"
  if [ "$(du -sm /tmp/ferro-mag | cut -f1)" -lt 60 ]; then tar -C /tmp -czf "$out/mag_run.tgz" ferro-mag; fi
fi
