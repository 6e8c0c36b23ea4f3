#!/usr/bin/env bash
# Threads on a shared machine (issue 16): `ferro run` of the embedded default case for 0.01 s
# (start-up and frame 0 included), unloaded and beside one busy process (`yes`), with the OpenMP
# runtime's own wait policy (OMP_WAIT_POLICY set empty), with PASSIVE (what `ferro run` sets
# when the variable is unset) and on one thread. Median of 3 wall times per setting.
#   bash scripts/bench_threads.sh [BUILD_DIR]      (default build-cpu)
# Writes threads_cpu_<commit>.jsonl into docs/data/.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
ferro=${1:-build-cpu}/ferro
rev=$(git rev-parse --short=12 HEAD)
[[ -z $(git status --porcelain -- engine kernels io) ]] || rev="$rev-dirty"
card="CPU ($(nproc) cores)"
data=docs/data
out=$data/threads_cpu_$rev.jsonl
tmp=$(mktemp -d)
trap 'pkill -P $$ yes 2>/dev/null; rm -rf "$tmp"' EXIT
: > "$out"
one() {  # env assignments...; prints wall seconds
  local t0 t1
  t0=$(date +%s.%N)
  env "$@" "$ferro" run --out "$tmp/run" --overwrite --quiet --set time.end=0.01 > /dev/null 2>&1
  t1=$(date +%s.%N)
  awk "BEGIN { print $t1 - $t0 }"
}
for load in 0 1; do
  busy=""
  if [[ $load == 1 ]]; then
    yes > /dev/null &
    busy=$!
    sleep 0.5
  fi
  for setting in "runtime default|OMP_WAIT_POLICY=" "passive|OMP_WAIT_POLICY=PASSIVE" \
    "one thread|OMP_NUM_THREADS=1"; do
    name=${setting%%|*}
    envs=${setting#*|}
    runs=()
    for _ in 1 2 3; do runs+=("$(one $envs)"); done
    python3 - "$name" "$envs" "$load" "$rev" "$card" "${runs[@]}" <<'PY' | tee -a "$out"
import json, statistics, sys
name, envs, load, rev, card, *runs = sys.argv[1:]
runs = [float(r) for r in runs]
print(json.dumps({"test": "threads_default_case_0.01s", "setting": name, "env": envs,
                  "busy_processes": int(load), "median_s": round(statistics.median(runs), 3),
                  "runs_s": [round(r, 3) for r in runs], "commit": rev, "card": card,
                  "command": "scripts/bench_threads.sh"}))
PY
  done
  [[ -n $busy ]] && kill "$busy"
done
echo "wrote $out"
