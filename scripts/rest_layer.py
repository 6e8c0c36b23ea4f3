#!/usr/bin/env python3
"""A layer without a field, left at rest (issue 15: "below Mc the surface stays flat and at rest"):
cases/layer_uniform.toml with its magnet off, 1 s, with each solver and some DFSPH settings; per
run the largest and RMS particle speed every 0.1 s, and where the fastest particle is. One JSON
line per run (commit, card "cpu").

  /usr/bin/python3 scripts/rest_layer.py --ferro build-cpu/ferro --out /tmp/rest > rest.jsonl
Needs VTK's Python (python3-paraview: /usr/bin/python3), as scripts/layer_sweep.py."""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import layer_sweep as L  # noqa: E402

RUNS = {
    "wcsph": ['sph.solver="wcsph"'],
    "dfsph": ['sph.solver="dfsph"'],
    "dfsph tolerances 1e-4": ['sph.solver="dfsph"', "sph.divergence_tolerance=1e-4",
                              "sph.density_tolerance=1e-4"],
    "dfsph dt_max 2.5e-4": ['sph.solver="dfsph"', "time.dt_max=2.5e-4"],
    "dfsph no surface tension": ['sph.solver="dfsph"', "fluid.surface_tension=0"],
}


def run(ferro, out, name, sets):
    d = os.path.join(out, name.replace(" ", "_"))
    cmd = [ferro, "run", "cases/layer_uniform.toml", "--out", d, "--set", "magnet[0].field=[0,0,0]",
           "--set", "time.end=1.0"]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    rc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    s = 0.0025  # the case's spacing, m
    rows = []
    for t, f in L.frames(d):
        if abs(round(t * 10) - t * 10) > 1e-6:
            continue
        x, _, v = L.load(d, f)
        sp = np.linalg.norm(v, axis=1)
        inner = L.interior(x, s, (0, 0), (0.025, 0.025))
        k = int(sp.argmax())
        rows.append({"t_s": round(t, 3), "vmax_m_s": float(sp.max()),
                     "vrms_m_s": float(np.sqrt((sp ** 2).mean())),
                     "vmax_interior_m_s": float(sp[inner].max()),
                     "fastest_height_m": float(x[k, 2]),
                     "fastest_wall_distance_m": float(min(x[k, 0], 0.025 - x[k, 0], x[k, 1],
                                                          0.025 - x[k, 1]))})
    rj = json.load(open(os.path.join(d, "run.json")))
    return {"bench": "rest_layer", "run": name, "set": sets, "exit": rc,
            "steps": rj.get("steps"), "mean_dt_s": rj.get("time_step", {}).get("mean_dt_s"),
            "series": rows}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ferro", default="build-cpu/ferro")
    ap.add_argument("--out", default="runs/rest_layer")
    a = ap.parse_args()
    rev = os.environ.get("GIT_REV") or subprocess.run(
        ["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True).stdout.strip()
    with ThreadPoolExecutor(2) as ex:
        res = list(ex.map(lambda kv: run(a.ferro, a.out, *kv), RUNS.items()))
    for r in res:
        r.update(commit=rev, card="cpu")
        print(json.dumps(r))


if __name__ == "__main__":
    main()
