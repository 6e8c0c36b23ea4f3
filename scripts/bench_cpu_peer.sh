#!/usr/bin/env bash
# CPU peer comparison in one run: ferro's WCSPH dam break against SPlisHSPlasH's (pip package
# pysplishsplash) on the same scene and fluid particle count, on this machine's cores.
#   bash scripts/bench_cpu_peer.sh [PARTICLES] [STEPS]
# Needs build/ferro (FERRO=... for another binary) and a Python with pysplishsplash (PYTHON=...,
# default python3; install it outside the repository, e.g. python3 -m venv /tmp/sphvenv &&
# /tmp/sphvenv/bin/pip install pysplishsplash). Prints both JSON lines and the ratio of median
# ms per step.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
n=${1:-100000}
steps=${2:-100}
py=${PYTHON:-python3}
threads=$(nproc)
ferro=$(OMP_NUM_THREADS=$threads "${FERRO:-build/ferro}" bench --backend cpu --particles "$n" \
  --steps "$steps" --warmup 10 | grep '^{')
peer=$(OMP_NUM_THREADS=$threads OMP_WAIT_POLICY=passive "$py" scripts/bench_splishsplash.py \
  --particles "$n" --steps "$steps" --warmup 10 --threads "$threads" | grep '^{')
echo "ferro:        $ferro"
echo "SPlisHSPlasH: $peer"
python3 - "$ferro" "$peer" <<'PY'
import json, sys
f, p = json.loads(sys.argv[1]), json.loads(sys.argv[2])
print("fluid particles: ferro %d, SPlisHSPlasH %d" % (f["particles"], p["particles"]))
print("median ms/step:  ferro %.2f, SPlisHSPlasH %.2f  ->  ferro is %.2fx faster"
      % (f["ms_per_step_median"], p["ms_per_step"], p["ms_per_step"] / f["ms_per_step_median"]))
PY
