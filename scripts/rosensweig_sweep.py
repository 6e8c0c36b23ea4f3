#!/usr/bin/env python3
"""Issue 17's measurements on cases/rosensweig_apg512a.toml ([spikes] method = "physical"):
runs the layer at applied fields B = b Bc (Bc = 17.22 mT, ferro's linear Langevin theory for
APG512a), each ramped from 0 over --ramp seconds and then held, and reads run.json's spike frames.

  onset      (default) for each b: the growth rate of the interior relief (RMS of the column
             tops one lambda_c from the walls), the largest slope of ln(relief) over --window
             seconds from --from s on (after the ramp and the first noise build-up of a
             layer at rest), while the relief is under half its largest; then the onset Bc as
             the zero of a line through the rates of the runs above 0.5 Bc against B^2 (near
             onset the rate is linear in eps = (B / Bc)^2 - 1, negative below it), in the
             applied B and in the bulk B = mu0 (H + M)_z at the layer's centre.
  amplitude  for each eps (--eps, from --bc, ferro's own onset), the pattern at the end (mean
             over the last --average seconds): tips, six-neighbour fraction, nearest-tip
             distance, mean height A against Gollwitzer et al. 2007's fit.

  python3 scripts/rosensweig_sweep.py --ferro build/ferro --out runs/rs [--mode onset]
      [--b 0.9 1.0 1.1 1.2 1.3] [--end 1.0] [--ramp 0.05] [--set key=value ...]
  python3 scripts/rosensweig_sweep.py --mode amplitude --bc 0.0172 --eps 0.1 0.2 0.44 ...
One JSON line per run and a summary line, to OUT/sweep.jsonl and stdout; numpy only (runs on the
GPU machine). GIT_REV names the commit where there is no .git.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

from layer_sweep import builtin_arrays  # the built-in writer's frames (scripts/)

MU0 = 4e-7 * math.pi
BC_THEORY = 0.0172226  # T: rosensweig() in kernels/seed_lj.h for APG512a (tests check it)
KC = math.sqrt(1236 * 9.81 / 0.03057)  # 1/m


def gollwitzer(eps):
    """Gollwitzer et al. 2007's fit, b1 (A kc)^2 - b2 (1 + eps) A kc - eps = 0 (m)."""
    if eps <= 0:
        return 0.0
    b1, b2 = 0.0889, 0.0873
    b = b2 * (1 + eps)
    return (b + math.sqrt(b * b + 4 * b1 * eps)) / (2 * b1) / KC


def last_frame_arrays(run):
    """Points, H and M of the last particle frame (the built-in writer's base64 arrays; VTK's
    writer is read through its Python where the built-in regex finds nothing)."""
    pvd = open(os.path.join(run, "particles.pvd")).read()
    f = re.findall(r'file="([^"]+)"', pvd)[-1]
    arrays = builtin_arrays(os.path.join(run, f))
    if "H" not in arrays:
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
        r = vtkXMLUnstructuredGridReader()
        r.SetFileName(os.path.join(run, f))
        r.Update()
        o = r.GetOutput()
        pd = o.GetPointData()
        arrays = {"Points": vtk_to_numpy(o.GetPoints().GetData()),
                  "H": vtk_to_numpy(pd.GetArray("H")), "M": vtk_to_numpy(pd.GetArray("M"))}
    return arrays["Points"], arrays["H"], arrays["M"]


def bulk_B(run, lo, hi, s):
    """mu0 (H + M)_z (T) of the particles within 2 spacings of the layer's centre column, in
    the lower half of the layer (the bulk, away from the pattern)."""
    x, H, M = last_frame_arrays(run)
    cx, cy = 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])
    top = np.median(x[:, 2]) * 2
    sel = (np.hypot(x[:, 0] - cx, x[:, 1] - cy) < 2 * s) & (x[:, 2] < 0.5 * top)
    if not sel.any():
        return None
    return float(MU0 * np.mean(H[sel, 2] + M[sel, 2]))


def pattern_means(frames, average):
    """The pattern over the frames of the last `average` seconds: tip counts averaged over all of
    them, the interior tips' six-neighbour fraction, nearest-tip distance and height over the
    frames that have interior tips (weighted by their count; a frame without one has no such
    value, and counting it as 0 would pull a sparse pattern's numbers down)."""
    last = [f for f in frames if f["t"] >= frames[-1]["t"] - average - 1e-9]
    out = {k: float(np.mean([f[k] for f in last])) for k in ("count", "interior")}
    w = [f["interior"] for f in last]
    for k in ("six_neighbour_fraction", "mean_nn_distance_m", "mean_height_m"):
        out[k] = float(np.average([f[k] for f in last], weights=w)) if sum(w) else 0.0
    return out


def growth_rate(t, relief, t_from, window):
    t, r = np.asarray(t), np.asarray(relief)
    keep = (t >= t_from - 1e-9) & (r > 0)
    t, r = t[keep], r[keep]
    if len(t) < 3:
        return None
    cap = 0.5 * r.max()
    best = None
    w = max(3, int(round(window / max(1e-9, t[1] - t[0]))) + 1)
    for i in range(0, len(t) - w + 1):
        if r[i:i + w].max() > cap and best is not None:
            continue
        slope = np.polyfit(t[i:i + w], np.log(r[i:i + w]), 1)[0]
        best = slope if best is None else max(best, slope)
    return float(best)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ferro", default="build/ferro")
    ap.add_argument("--case", default="cases/rosensweig_apg512a.toml")
    ap.add_argument("--out", default="runs/rosensweig_sweep")
    ap.add_argument("--mode", choices=["onset", "amplitude"], default="onset")
    ap.add_argument("--b", type=float, nargs="+", default=[0.9, 1.0, 1.1, 1.2, 1.3])
    ap.add_argument("--eps", type=float, nargs="+", default=[0.1, 0.2, 0.44])
    ap.add_argument("--bc", type=float, default=BC_THEORY, help="T, the onset eps refers to")
    ap.add_argument("--end", type=float, default=1.0)
    ap.add_argument("--ramp", type=float, default=0.05)
    ap.add_argument("--window", type=float, default=0.1)
    ap.add_argument("--from", dest="t_from", type=float, default=0.2)
    ap.add_argument("--average", type=float, default=0.1)
    ap.add_argument("--fps", type=float, default=50)
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--summarize", metavar="JSONL",
                    help="only print the onset summary of an earlier sweep's lines")
    a = ap.parse_args()
    if a.summarize:
        rows = [json.loads(x) for x in open(a.summarize) if x.strip()]
        rows = [r for r in rows if "summary" not in r]
        print(json.dumps(onset_summary(rows, rows[0]["commit"], rows[0]["spacing_m"], a.t_from,
                                       a.window)))
        return
    s, lo, hi = 0.0005, (0.0, 0.0), (0.08, 0.08)
    for kv in a.sets:
        k, v = kv.split("=", 1)
        if k == "fluid.spacing":
            s = float(v)
        if k == "domain.max":
            hi = tuple(json.loads(v)[:2])
        if k == "domain.min":
            lo = tuple(json.loads(v)[:2])
    rev = os.environ.get("GIT_REV") or subprocess.run(
        ["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
        text=True).stdout.strip() or "unknown"
    os.makedirs(a.out, exist_ok=True)
    fields = ([b * BC_THEORY for b in a.b] if a.mode == "onset"
              else [a.bc * math.sqrt(1 + e) for e in a.eps])
    rows = []
    with open(os.path.join(a.out, "sweep.jsonl"), "w") as jl:
        for B in fields:
            h0 = B / MU0
            run = os.path.join(a.out, f"{a.mode}_{B * 1e3:.3f}mT")
            cmd = [a.ferro, "run", a.case, "--backend", a.backend, "--quiet", "--overwrite",
                   "--out", run, "--set", f"time.end={a.end}", "--set", f"output.fps={a.fps}",
                   "--set", f"magnet[0].field=[0,0,{h0:.2f}]",
                   "--set", f"magnet[0].key[1].field=[0,0,{h0:.2f}]",
                   "--set", f"magnet[0].key[1].t={a.ramp}"]
            for kv in a.sets:
                cmd += ["--set", kv]
            t0 = time.time()
            rc = subprocess.run(cmd, capture_output=True, text=True).returncode
            row = {"mode": a.mode, "B_T": B, "B_over_Bc_theory": B / BC_THEORY,
                   "eps": (B / a.bc) ** 2 - 1, "bc_T": a.bc, "H0_A_m": h0, "exit": rc,
                   "wall_s": round(time.time() - t0, 1), "spacing_m": s, "commit": rev,
                   "backend": a.backend, "sets": a.sets, "end_s": a.end, "ramp_s": a.ramp}
            try:
                j = json.load(open(os.path.join(run, "run.json")))
                fr = j["spikes"]["frames"]
                row["particles"] = j["particles"]["fluid"]
                row["device"] = j.get("device")
                row["steps"] = j.get("steps")
                t = [f["t"] for f in fr]
                rel = [f["interior_relief_m"] for f in fr]
                row["relief_end_m"] = rel[-1]
                row["growth_rate_1_s"] = growth_rate(t, rel, max(a.ramp, a.t_from), a.window)
                row.update(pattern_means(fr, a.average))
                row["fit_height_m"] = gollwitzer(row["eps"])
                row["bulk_B_T"] = bulk_B(run, lo, hi, s)
            except Exception as e:  # a run that wrote no frame
                row["error"] = str(e)
            jl.write(json.dumps(row) + "\n")
            jl.flush()
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
        if a.mode == "onset":
            summary = onset_summary(rows, rev, s, a.t_from, a.window)
            jl.write(json.dumps(summary) + "\n")
            print(json.dumps(summary))


def onset_summary(rows, rev, s, t_from, window):
    """The onset two ways. (1) The zero of a line through the growth rates of the runs above
    0.5 Bc against B^2, in applied and bulk B: meaningful only where the rates stand above their
    scatter below the onset (`rate_noise_1_s`: the largest |rate| of the runs without a
    pattern). (2) The bracket of the pattern: the highest field without one and the lowest with
    one, a pattern being at least 3 interior tips and an interior relief 1.5 times the lowest
    field's (the noise floor of a layer at rest)."""
    g = [r for r in rows if r.get("growth_rate_1_s") is not None and r["B_over_Bc_theory"] > 0.5]
    summary = {"summary": "onset", "commit": rev, "spacing_m": s, "runs": len(rows),
               "fitted": len(g), "bc_theory_T": BC_THEORY, "measured_T": 0.01675,
               "from_s": t_from, "window_s": window}
    for key, name in (("B_T", "applied"), ("bulk_B_T", "bulk")):
        pts = [(r[key], r["growth_rate_1_s"]) for r in g if r.get(key)]
        if len(pts) < 2:
            continue
        p = np.polyfit([B * B for B, _ in pts], [k for _, k in pts], 1)
        b2 = -p[1] / p[0] if p[0] > 0 else -1
        bc = math.sqrt(b2) if b2 > 0 else None
        summary[f"bc_{name}_T"] = bc
        summary[f"fit_{name}_slope_1_s_T2"] = p[0]
        if bc:
            summary[f"bc_{name}_vs_theory"] = bc / BC_THEORY - 1
    done = sorted((r for r in rows if "relief_end_m" in r), key=lambda r: r["B_T"])
    if done:
        floor = done[0]["relief_end_m"]
        has = [r["interior"] >= 3 and r["relief_end_m"] >= 1.5 * floor for r in done]
        summary["rate_noise_1_s"] = max([abs(r["growth_rate_1_s"] or 0)
                                         for r, h in zip(done, has) if not h] or [0])
        first = next((i for i, h in enumerate(has) if h), None)
        if first is not None and first > 0 and not any(has[:first]):
            lo, hi = done[first - 1], done[first]
            summary["pattern_bracket_B_over_Bc"] = [lo["B_over_Bc_theory"],
                                                    hi["B_over_Bc_theory"]]
            summary["pattern_bracket_bulk_B_T"] = [lo.get("bulk_B_T"), hi.get("bulk_B_T")]
    return summary


if __name__ == "__main__":
    main()
