#!/usr/bin/env python3
"""Issue 17's benchmark, read from one run's run.json: a Rosensweig layer run from rest (the case's
field ramp included) until its pattern has settled, i.e. until the interior tips' mean height A
changes by less than 1% per 0.1 s, and the wall time that took.

  python3 scripts/rosensweig_settle.py RUN_DIR [--window 0.1] [--change 0.01]

Prints one JSON line: the settle time (simulated s) and the run's wall time at it (s, from the
frames' `wall_s`: setup, steps and output), the pattern there (tips, interior, six-neighbour
fraction, mean nearest-tip distance, mean height), the particles, steps, mean dt, what bound the
time step (run.json time_step) and where the time went (run.json stages, s and share). A run that
has not settled says so (settled false, the last frame's numbers). The mean height must be
positive at both ends of the window, so a flat layer (no tips) never counts as settled."""
import argparse
import json
import os
import sys


def settle(frames, window, change):
    """The first frame i with a frame j at t_i - window (within half a frame) such that both have
    interior tips and |A_i - A_j| < change * A_i; None if none."""
    for i, f in enumerate(frames):
        a = f.get("mean_height_m") or 0
        if f.get("interior", 0) <= 0 or a <= 0:
            continue
        best = None
        for g in frames[:i]:
            if abs(f["t"] - window - g["t"]) < 0.5 * (frames[1]["t"] - frames[0]["t"]) + 1e-9:
                best = g
        if best is None or best.get("interior", 0) <= 0 or (best.get("mean_height_m") or 0) <= 0:
            continue
        if abs(a - best["mean_height_m"]) < change * a:
            return i
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("--window", type=float, default=0.1, help="s (issue 17: 0.1)")
    ap.add_argument("--change", type=float, default=0.01, help="relative (issue 17: 0.01)")
    a = ap.parse_args()
    j = json.load(open(os.path.join(a.run, "run.json")))
    frames = j.get("spikes", {}).get("frames", [])
    if len(frames) < 2:
        sys.exit("rosensweig_settle.py: %s has fewer than 2 spike frames (not a physical-mode run?)"
                 % a.run)
    i = settle(frames, a.window, a.change)
    f = frames[i if i is not None else -1]
    total = sum(s["seconds"] for s in j.get("stages", [])) or 1.0
    out = {
        "case": j.get("case"), "commit": j.get("git_revision"), "device": j.get("device"),
        "backend": j.get("backend"), "status": j.get("status"),
        "particles": j.get("particles", {}).get("fluid"),
        "settled": i is not None, "window_s": a.window, "change": a.change,
        "t_settle_s": f["t"], "wall_at_settle_s": f.get("wall_s"),
        "tips": f.get("count"), "interior": f.get("interior"),
        "six_neighbour_fraction": f.get("six_neighbour_fraction"),
        "mean_nn_distance_m": f.get("mean_nn_distance_m"), "mean_height_m": f.get("mean_height_m"),
        "simulated_s": j.get("simulated_time_s"), "wall_s": j.get("wall_s"),
        "steps": j.get("steps"), "mean_dt_s": j.get("time_step", {}).get("mean_dt_s"),
        "time_step": j.get("time_step"),
        "stages": {s["name"]: [round(s["seconds"], 3), round(s["seconds"] / total, 4)]
                   for s in j.get("stages", [])},
        "overrides": j.get("overrides"),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
