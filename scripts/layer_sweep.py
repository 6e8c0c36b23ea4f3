#!/usr/bin/env python3
"""The issue-15 sweep: cases/layer_uniform.toml at bulk magnetization M = k Mc for each k, with
each solver, with the ambient pressure (derived, the default) and without it (--set
fluid.ambient_pressure=0, the liquid before issue 15). One JSON line per run: exit code, steps,
the liquid's median density and volume N m / median(rho) (extremes over the frames), particles
apart from the liquid (links < 1.6 spacings), and the interior surface (>= 2 spacings from the
walls) at the end: mean and RMS height, largest speed.

  /usr/bin/python3 scripts/layer_sweep.py --ferro build/ferro --out runs/layer_sweep \\
      [--k 0 0.5 1 2 3.5 5] [--solvers wcsph dfsph] [--ambient on off] [--set key=value ...]
Writes OUT/sweep.jsonl and prints a Markdown table (docs/physics.md quotes one). Needs VTK's
Python (Debian's python3-paraview, hence /usr/bin/python3) and scipy where they exist; without
them (the GPU machine) it reads the built-in writer's files with numpy alone. GIT_REV names the
commit where there is no .git.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

MU0 = 4e-7 * np.pi


def critical_magnetization(chi, rho, g, sigma):
    return np.sqrt(2 * (2 + chi) / (1 + chi) * np.sqrt(rho * g * sigma) / MU0)


def frames(run):
    pvd = open(os.path.join(run, "particles.pvd")).read()
    return [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)]


def load(run, f):
    """Positions, densities, velocities of one frame: through VTK's Python where it exists,
    else (the GPU machine: numpy only) from the built-in writer's base64 arrays."""
    try:
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    except ImportError:
        return load_builtin(os.path.join(run, f))
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(os.path.join(run, f))
    r.Update()
    o = r.GetOutput()
    pd = o.GetPointData()
    return (vtk_to_numpy(o.GetPoints().GetData()), vtk_to_numpy(pd.GetArray("density")),
            vtk_to_numpy(pd.GetArray("velocity")))


def load_builtin(path):
    arrays = builtin_arrays(path)
    return arrays["Points"], arrays["density"], arrays["velocity"]


def builtin_arrays(path):
    """Every array of a frame in io/vtk_writer.cpp's built-in format (<DataArray
    format="binary">: base64 of a UInt32 byte count and the raw little-endian data), by name;
    the points as "Points". Empty for a file VTK's own writer made (appended raw data)."""
    import base64
    text = open(path, encoding="latin-1").read()
    arrays = {}
    for m in re.finditer(r'<DataArray type="(\w+)"(?: Name="([^"]*)")?(?: NumberOfComponents='
                         r'"(\d+)")? format="binary">\s*([A-Za-z0-9+/=]*)\s*</DataArray>', text):
        kind, name, comps, data = m.group(1), m.group(2) or "", int(m.group(3) or 1), m.group(4)
        raw = base64.b64decode(data)[4:]
        dt = {"Float32": np.float32, "Int32": np.int32, "Float64": np.float64}.get(kind, np.uint8)
        a = np.frombuffer(raw, dtype=dt)
        arrays.setdefault(name or "Points", a.reshape(-1, comps) if comps > 1 else a)
    return arrays


def detached(x, s):
    """Particles outside the largest cluster of links shorter than 1.6 s."""
    n = len(x)
    try:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.spatial import cKDTree
    except ImportError:  # numpy only: a cell grid and union-find
        parent = np.arange(n)

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i
        h = 1.6 * s
        cell = np.floor(x / h).astype(np.int64)
        cells = {}
        for i, c in enumerate(map(tuple, cell)):
            cells.setdefault(c, []).append(i)
        for c, members in cells.items():
            near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                    for j in cells.get((c[0] + dx, c[1] + dy, c[2] + dz), [])]
            near = np.array(near)
            for i in members:
                d2 = np.sum((x[near] - x[i]) ** 2, axis=1)
                for j in near[d2 < h * h]:
                    ri, rj = find(i), find(j)
                    if ri != rj:
                        parent[ri] = rj
        roots = np.array([find(i) for i in range(n)])
        return int(n - np.bincount(roots).max())
    p = cKDTree(x).query_pairs(1.6 * s, output_type="ndarray")
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n)) if len(p) else \
        coo_matrix((n, n))
    _, lab = connected_components(g, directed=False)
    return int(n - np.bincount(lab).max())


def interior(x, s, lo, hi):
    """Particles at least 2 spacings from the side walls [lo, hi] (x and y)."""
    m = 2 * s
    return ((x[:, 0] > lo[0] + m) & (x[:, 0] < hi[0] - m) & (x[:, 1] > lo[1] + m) &
            (x[:, 1] < hi[1] - m))


def measure(run, s, lo, hi, rho0):
    out = {"rho_med_min": 1e9, "rho_med_max": 0, "vol_min": 1e9, "vol_max": 0, "detached_max": 0}
    n0 = None
    for t, f in frames(run):
        x, rho, v = load(run, f)
        med = float(np.median(rho))
        vol = rho0 / med  # N m / median(rho) over N m / rho0
        out["rho_med_min"] = min(out["rho_med_min"], med / rho0)
        out["rho_med_max"] = max(out["rho_med_max"], med / rho0)
        out["vol_min"] = min(out["vol_min"], vol)
        out["vol_max"] = max(out["vol_max"], vol)
        out["detached_max"] = max(out["detached_max"], detached(x, s))
        n0 = n0 or len(x)
    inner = interior(x, s, lo, hi)
    xi = x[inner]
    cols = {}
    for (i, j), z in zip(np.floor(xi[:, :2] / s).astype(int), xi[:, 2]):
        cols[(i, j)] = max(cols.get((i, j), -1e9), z)
    # The liquid may leave the interior (climbing the walls or the spikes): its top is then
    # undefined (NaN) and the highest particle anywhere stands for the top's maximum.
    top = np.array(list(cols.values())) if cols else np.array([np.nan])
    out.update({"t_end": t, "top_mean_mm": 1e3 * top.mean(), "top_rms_mm": 1e3 * top.std(),
                "top_max_mm": 1e3 * (top.max() if cols else x[:, 2].max()),
                "interior_columns": len(cols),
                "vmax_interior": float(np.linalg.norm(v[inner], axis=1).max()) if inner.any()
                else 0.0, "vmean": float(np.linalg.norm(v, axis=1).mean()),
                "nn_spacing_median": nn_spacing(x) / s})
    return out


def nn_spacing(x):
    """Median nearest-neighbour distance (m): a geometric check of the volume that does not read
    the particles' densities (with the continuity density those are state)."""
    q = np.arange(len(x)) if len(x) <= 4000 else \
        np.random.default_rng(0).choice(len(x), 4000, replace=False)  # a sample of large runs
    best = np.full(len(q), np.inf)
    for a in range(0, len(q), 128):
        k = q[a:a + 128]
        d2 = np.sum((x[k, None, :] - x[None, :, :]) ** 2, axis=2)
        d2[np.arange(len(k)), k] = np.inf
        best[a:a + 128] = d2.min(axis=1)
    return float(np.median(np.sqrt(best)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ferro", default="build/ferro")
    ap.add_argument("--case", default="cases/layer_uniform.toml")
    ap.add_argument("--out", default="runs/layer_sweep")
    ap.add_argument("--k", type=float, nargs="+", default=[0, 0.5, 1, 2, 3.5, 5])
    ap.add_argument("--solvers", nargs="+", default=["wcsph", "dfsph"])
    ap.add_argument("--ambient", nargs="+", default=["on", "off"])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--ramp", action="store_true",
                    help="the field rises from 0 to H0 along the case's first [[magnet.key]] "
                    "(a --case whose magnet[0] has one key, e.g. t = 0.1) instead of being "
                    "switched on at t = 0")
    a = ap.parse_args()
    # The case's constants (cases/layer_uniform.toml): chi 1.6, rho 1210, sigma 0.029, g 9.81,
    # spacing 2.5 mm (or a --set fluid.spacing), the container 25 x 25 mm.
    chi, rho0, sigma, g = 1.6, 1210.0, 0.029, 9.81
    s = 0.0025
    for kv in a.sets:
        if kv.startswith("fluid.spacing="):
            s = float(kv.split("=", 1)[1])
    lo, hi = (0, 0), (0.025, 0.025)
    for kv in a.sets:
        if kv.startswith("domain.max="):
            v = json.loads(kv.split("=", 1)[1])
            hi = (v[0], v[1])
    mc = critical_magnetization(chi, rho0, g, sigma)
    os.makedirs(a.out, exist_ok=True)
    rev = os.environ.get("GIT_REV") or subprocess.run(
        ["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
        text=True).stdout.strip() or "unknown"
    rows = []
    with open(os.path.join(a.out, "sweep.jsonl"), "w") as jl:
        for amb in a.ambient:
            for solver in a.solvers:
                for k in a.k:
                    h0 = k * mc * (1 + chi) / chi
                    run = os.path.join(a.out, f"{solver}_{amb}_{k:g}")
                    cmd = [a.ferro, "run", a.case, "--backend", a.backend, "--quiet",
                           "--overwrite", "--out", run, "--set", f"sph.solver=\"{solver}\"",
                           "--set", f"magnet[0].field=[0,0,{0 if a.ramp else h0:.1f}]"]
                    if a.ramp:
                        cmd += ["--set", f"magnet[0].key[0].field=[0,0,{h0:.1f}]"]
                    if amb == "off":
                        cmd += ["--set", "fluid.ambient_pressure=0"]
                    for kv in a.sets:
                        cmd += ["--set", kv]
                    t0 = time.time()
                    rc = subprocess.run(cmd, capture_output=True, text=True).returncode
                    row = {"solver": solver, "ambient": amb, "M_over_Mc": k, "H0_A_m": h0,
                           "exit": rc, "wall_s": round(time.time() - t0, 1), "commit": rev,
                           "backend": a.backend, "sets": a.sets, "case": a.case,
                           "ramp": a.ramp}
                    try:
                        j = json.load(open(os.path.join(run, "run.json")))
                        row.update({"steps": j.get("steps"), "t_s": j.get("simulated_time_s"),
                                    "ambient_pressure_Pa": j["parameters"].get(
                                        "ambient_pressure_Pa"),
                                    "density": j["parameters"].get("density", "summation"),
                                    "c_m_s": j["parameters"].get("speed_of_sound_m_s")})
                        row.update(measure(run, s, lo, hi, rho0))
                    except Exception as e:  # a run that wrote no frame
                        row["error"] = str(e)
                    jl.write(json.dumps(row) + "\n")
                    jl.flush()
                    rows.append(row)
                    print(json.dumps(row), file=sys.stderr)
    print(table(rows))


def table(rows):
    h = ("| solver | ambient | M / Mc | p_a (Pa) | exit | t (s) | median rho / rho0 (min-max) | "
         "volume (min-max) | detached | interior top RMS (mm) | top max (mm) | v max (m/s) |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        if "rho_med_min" not in r:
            h += f"| {r['solver']} | {r['ambient']} | {r['M_over_Mc']:g} | | {r['exit']} | | | | | | | |\n"
            continue
        h += (f"| {r['solver']} | {r['ambient']} | {r['M_over_Mc']:g} | "
              f"{r.get('ambient_pressure_Pa') or 0:.0f} | {r['exit']} | {r['t_end']:.2f} | "
              f"{r['rho_med_min']:.3f}-{r['rho_med_max']:.3f} | {r['vol_min']:.3f}-{r['vol_max']:.3f} | "
              f"{r['detached_max']} | {r['top_rms_mm']:.2f} | {r['top_max_mm']:.1f} | "
              f"{r['vmax_interior']:.3f} |\n")
    return h


if __name__ == "__main__":
    if sys.argv[1:2] == ["--table"]:  # --table FILE.jsonl: the Markdown table of a result file
        print(table([json.loads(l) for l in open(sys.argv[2])]))
    else:
        main()
