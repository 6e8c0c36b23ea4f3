#!/usr/bin/env python3
"""Plot `ferro bench accuracy`'s accuracy.csv: error against cost, log-log.

usage: accuracy_plot.py DIR/accuracy.csv [OUT.png]

One panel per main metric (a normalized combined error would hide which knob buys which
error; the panels keep them apart). x: wall seconds per simulated second; y: the row's error
against the reference. One marker per knob family; the Pareto front (no row both cheaper and
more accurate) as a step line. Rows with a zero, nan or failed value are left out of a panel
(the reference itself has error 0)."""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    ("field_fixed_rel_rms", "field error, fixed configuration\n(relative RMS of |H - H_ref|)"),
    ("density_vs_ref_rms", "density vs reference\n(RMS of (rho - rho_ref) / rho0)"),
    ("surface_mean_dist_m", "surface mesh mean distance (m)"),
    ("height_mean_diff_m", "|mean surface height - reference| (m)"),
]
MARKERS = {"baseline": "*", "sph": "s", "time": "o", "magnetics": "^", "field": "v",
           "surface": "D", "spikes": "P", "reference": "*"}
# The spikes grid (--grid spikes, issue 17): the spikes themselves against the cost, each panel
# with its target as a dashed line where one exists (the hexagonal spacing 2 lambda_c / sqrt3,
# Gollwitzer et al. 2007's fit at the run's eps, issue 17's 70% six-neighbour fraction).
SPIKE_PANELS = [
    ("spike_tips_interior", "interior tips", None),
    ("spike_mean_nn_m", "mean nearest-tip distance (m)", "hex_spacing_m"),
    ("spike_mean_height_m", "mean tip height A (m)", "fit_height_m"),
    ("spike_six_fraction", "six-neighbour fraction", 0.7),
]


def num(s):
    try:
        v = float(s)
    except ValueError:
        return math.nan
    return v


def pareto(points):
    """Points (cost, error) on the lower-left front, by cost."""
    front, best = [], math.inf
    for c, e in sorted(points):
        if e < best:
            front.append((c, e))
            best = e
    return front


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else path.rsplit(".", 1)[0] + ".png"
    rows = [r for r in csv.DictReader(open(path)) if r["status"] == "ok"]
    if any(r["family"] == "spikes" for r in rows):
        return spikes_plot(rows, out)
    panels = [(k, t) for k, t in PANELS if any(math.isfinite(num(r[k])) for r in rows)]
    ncol = min(2, len(panels))
    nrow = (len(panels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.6 * ncol, 4.4 * nrow), squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax, (key, title) in zip(axes, panels):
        pts = []
        for fam in dict.fromkeys(r["family"] for r in rows):
            xs, ys = [], []
            for r in rows:
                if r["family"] != fam:
                    continue
                c, e = num(r["wall_s_per_sim_s"]), abs(num(r[key]))
                if not (math.isfinite(c) and math.isfinite(e) and c > 0 and e > 0):
                    continue
                xs.append(c)
                ys.append(e)
                pts.append((c, e))
                ax.annotate(r["knob"].replace("magnetics.", "").replace("surface.", ""), (c, e),
                            fontsize=6, xytext=(3, 3), textcoords="offset points")
            if xs:
                ax.scatter(xs, ys, marker=MARKERS.get(fam, "x"), label=fam, s=40)
        front = pareto(pts)
        if front:
            ax.step([c for c, _ in front], [e for _, e in front], where="post", color="k",
                    lw=0.8, alpha=0.6, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall s per simulated s")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


def spikes_plot(rows, out):
    """One panel per spike metric: each row's value against its cost (the reference is the
    physical mode, the spikes rows the seed mode)."""
    fig, axes = plt.subplots(2, 2, figsize=(11.2, 8.8), squeeze=False)
    for ax, (key, title, target) in zip(axes.ravel(), SPIKE_PANELS):
        top_x = top_y = 0.0
        for r in rows:
            c, v = num(r["wall_s_per_sim_s"]), num(r.get(key, "nan"))
            if not (math.isfinite(c) and math.isfinite(v) and c > 0):
                continue
            label = "physical (reference)" if r["family"] == "reference" else r["knob"]
            ax.scatter([c], [v], marker=MARKERS.get(r["family"], "x"), s=60, label=label)
            top_x, top_y = max(top_x, c), max(top_y, v)
            t = num(r.get(target, "nan")) if isinstance(target, str) else target
            if t is not None and math.isfinite(t):
                ax.axhline(t, ls="--", lw=0.8, color="k", alpha=0.6)
                top_y = max(top_y, t)
        # Two modes, costs within a small factor: linear axes from 0.
        ax.set_xlim(0, 1.15 * top_x if top_x > 0 else 1)
        ax.set_ylim(0, 1.15 * top_y if top_y > 0 else 1)
        ax.set_xlabel("wall s per simulated s")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
