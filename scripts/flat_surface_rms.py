#!/usr/bin/env python3
"""Issue 18's flatness measure: a resting flat layer's reconstructed surface against a plane, in
both surface modes. One run per mode of a generated case (a 40 x 40 x 6 mm water-like layer at
SPACING, DFSPH by default, settled from its lattice start for END s); the last surface frame's
top-face vertices (normal within 45 degrees of +z, at least 6 spacings from the side walls) are
fitted with a plane z = a x + b y + c, and the RMS and largest residual are reported in spacings
(issue 18: RMS < 0.05 spacing). The first frame (the lattice start) is reported beside it.
With --tilt DEG gravity leans by that angle in the x-z plane, so the liquid settles with its
surface sloped by DEG across the lattice it started on (where terraces would show); the layer
is then --depth deep (default 6 mm, or 6 mm plus the rise across the box), and the plane fit
takes the slope.

  /usr/bin/python3 scripts/flat_surface_rms.py --ferro build-cpu/ferro [--spacing 0.001]
      [--end 0.4] [--solver dfsph] [--tilt 0] [--depth M] [--out DIR] > flat.jsonl

Needs VTK's Python module (the `python3-paraview` / `python3-vtk9` package: /usr/bin/python3)."""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

CASE = """name = "flat"
gravity = [{gx}, 0, {gz}]
[time]
end = {end}
dt_max = 1e-3
[output]
fps = {fps}
fields = ["velocity", "density"]
[domain]
min = [0, 0, 0]
max = [0.04, 0.04, {top}]
[fluid]
spacing = {s}
density = 1000
viscosity = 0.01
[[fluid.block]]
min = [0, 0, 0]
max = [0.04, 0.04, {depth}]
[sph]
solver = "{solver}"
[surface]
mode = "{mode}"
"""


def plane_rms(path, s, lx=0.04, ly=0.04):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy as v2n
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    x = v2n(o.GetPoints().GetData())
    n = v2n(o.GetPointData().GetArray("normal"))
    m = 6 * s
    sel = ((x[:, 0] > m) & (x[:, 0] < lx - m) & (x[:, 1] > m) & (x[:, 1] < ly - m)
           & (n[:, 2] > 0.7) & (x[:, 2] > 0.003))
    z = x[sel, 2]
    A = np.c_[x[sel, 0], x[sel, 1], np.ones(int(sel.sum()))]
    coef, *_ = np.linalg.lstsq(A, z, rcond=None)
    res = z - A @ coef
    # Beside the plane, a cubic in x and y: what a slow slosh or a meniscus bends away from the
    # plane, so what is left is the particle-scale roughness (terraces).
    X, Y = x[sel, 0], x[sel, 1]
    C = np.c_[tuple(X ** i * Y ** j for i in range(4) for j in range(4 - i))]
    cc, *_ = np.linalg.lstsq(C, z, rcond=None)
    rc = z - C @ cc
    return {"vertices": int(sel.sum()), "mean_height_spacings": float(z.mean() / s),
            "rms_spacings": float(np.sqrt(np.mean(res ** 2)) / s),
            "max_spacings": float(np.abs(res).max() / s),
            "cubic_rms_spacings": float(np.sqrt(np.mean(rc ** 2)) / s)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ferro", required=True)
    ap.add_argument("--spacing", type=float, default=0.001)
    ap.add_argument("--end", type=float, default=0.4)
    ap.add_argument("--solver", default="dfsph")
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--out", default=None)
    ap.add_argument("--tilt", type=float, default=0.0, help="degrees")
    ap.add_argument("--depth", type=float, default=None, help="m")
    ap.add_argument("--reuse", action="store_true",
                    help="measure the runs already in --out (same settings) instead of running")
    a = ap.parse_args()
    t = np.radians(a.tilt)
    depth = a.depth if a.depth else 0.006 + 0.04 * np.tan(t)
    gx, gz = 9.81 * np.sin(t), -9.81 * np.cos(t)
    out = a.out or tempfile.mkdtemp(prefix="flat_")
    os.makedirs(out, exist_ok=True)
    for mode in ("isotropic", "anisotropic"):
        case = os.path.join(out, f"flat_{mode}.toml")
        open(case, "w").write(CASE.format(end=a.end, fps=1.0 / a.end, s=a.spacing,
                                          solver=a.solver, mode=mode, gx=f"{gx:.6g}",
                                          gz=f"{gz:.6g}", depth=f"{depth:.6g}",
                                          top=f"{max(0.02, 2.5 * depth):.6g}"))
        run = os.path.join(out, mode)
        p = subprocess.CompletedProcess([], 0) if a.reuse and os.path.exists(
            os.path.join(run, "run.json")) else subprocess.run([a.ferro, "run", case, "--backend", a.backend, "--quiet", "--overwrite",
                            "--out", run], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"flat_surface_rms.py: ferro failed ({p.returncode}): {p.stderr[-2000:]}")
        frames = sorted(glob.glob(os.path.join(run, "surface", "*.vtp")))
        j = json.load(open(os.path.join(run, "run.json")))
        print(json.dumps({
            "mode": mode, "solver": a.solver, "spacing_m": a.spacing, "t_s": a.end,
            "tilt_deg": a.tilt, "depth_m": depth,
            "particles": j["particles"]["fluid"], "commit": j["git_revision"],
            "device": j["device"], "start": plane_rms(frames[0], a.spacing),
            "settled": plane_rms(frames[-1], a.spacing)}), flush=True)


if __name__ == "__main__":
    main()
