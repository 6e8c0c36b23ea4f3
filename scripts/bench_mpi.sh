#!/usr/bin/env bash
# `mpirun -np N ferro run` on this host's CPU cores (issue 19), against one rank: wall ms per
# step, by stage, for N = 1 2 ... (NPS), one OpenMP thread a rank, REPEATS runs each (median of
# the runs' mean ms per step). Prints one JSON line per rank count (commit, CPU, ranks,
# particles, ms per step, particle-steps per second, bytes per particle, ms per step by stage).
#   bash scripts/bench_mpi.sh [CASE] [--set key=value ...]
# FERRO (default build/ferro), NPS (default "1 2"), REPEATS (default 3). Default case: the dam
# break at 6.25 mm (23k fluid particles) for 0.05 s. Magnet cases add the field method and, with
# the tree across ranks, rank 0's received locally essential tree (nodes, particles).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ferro=${FERRO:-build/ferro}
case_file=${1:-cases/dam_break.toml}
shift || true
sets=("$@")
((${#sets[@]})) || sets=(--set fluid.spacing=0.00625 --set time.end=0.05 --set output.fps=20)
export OMP_NUM_THREADS=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_ALLOW_RUN_AS_ROOT=1 \
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rev=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
cpu=$(grep -m1 "model name" /proc/cpuinfo | sed 's/.*: //')
for np in ${NPS:-1 2}; do
  runs=()
  for ((k = 0; k < ${REPEATS:-3}; ++k)); do
    out=$work/np${np}_$k
    mpiexec -n "$np" "$ferro" run "$case_file" "${sets[@]}" --set output.checkpoint_every=0 \
      --quiet --out "$out" >/dev/null 2>&1
    runs+=("$out/run.json")
  done
  python3 - "$rev" "$cpu" "$np" "$case_file" "${runs[@]}" <<'PY'
import json, statistics, sys
rev, cpu, np_, case = sys.argv[1:5]
runs = [json.load(open(p)) for p in sys.argv[5:]]
per = [r["wall_s"] * 1e3 / r["steps"] for r in runs]
med = statistics.median(per)
best = runs[per.index(med)]
n = best["particles"]["fluid"]
stages = {s["name"]: round(s["seconds"] * 1e3 / best["steps"], 3) for s in best["stages"]}
print(json.dumps({"bench": "mpi_cpu", "commit": rev, "card": "cpu: " + cpu, "case": case,
                  "ranks": int(np_), "threads_per_rank": 1, "particles": n,
                  "steps": best["steps"], "ms_per_step_median": round(med, 3),
                  "ms_per_step_runs": [round(p, 3) for p in per],
                  "particle_steps_per_s": round(n * 1e3 / med),
                  "bytes_per_particle_rank0": round(best["backend_bytes_per_particle"], 1),
                  "mean_ghosts_rank0": round(best["ranks"]["mean_ghosts"]),
                  "owned_rank0": best["ranks"]["owned"],
                  "ms_per_step_by_stage_rank0": stages,
                  "field_method": best.get("magnetics", {}).get("field_method"),
                  "let_received_nodes_rank0": best["ranks"].get("let_received_nodes"),
                  "let_received_particles_rank0": best["ranks"].get("let_received_particles")}))
PY
done
