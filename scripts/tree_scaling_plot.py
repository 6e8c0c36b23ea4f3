#!/usr/bin/env python3
"""Plot `ferro bench --tree` JSON lines: field-sweep time against particles, log-log.

usage: tree_scaling_plot.py OUT.png LABEL=FILE.jsonl [LABEL=FILE.jsonl ...]

Each FILE holds the JSON lines that `ferro bench --tree` prints (grep '^{'). Per file and
opening angle: the tree's field sweep (moments + sweep, ms) and, dashed, the sweep plus one
build; the all-pairs field time (measured, or extrapolated as n^2 where the bench marks it
estimated: drawn dotted); and a grey N log N line through the theta = 0.3 point at the
smallest size, so that a curve bending up from it would grow faster than N log N.
"""
import json
import math
import sys


def load(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                rows.append(json.loads(line))
    return rows


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = sys.argv[1]
    series = [a.split("=", 1) for a in sys.argv[2:]]
    fig, axes = plt.subplots(1, len(series), figsize=(6.5 * len(series), 5), squeeze=False)
    for ax, (label, path) in zip(axes[0], series):
        rows = load(path)
        thetas = sorted({r["theta"] for r in rows})
        for th in thetas:
            rs = sorted((r for r in rows if r["theta"] == th), key=lambda r: r["particles"])
            n = [r["particles"] for r in rs]
            (line,) = ax.loglog(n, [r["field_ms"] for r in rs], "o-", label=f"tree, theta {th:g}")
            ax.loglog(n, [r["field_ms"] + r["build_ms"] for r in rs], "--",
                      color=line.get_color(), alpha=0.6)
        ap = {}
        for r in rows:
            ap[r["particles"]] = (r["all_pairs_field_ms"], r["all_pairs_estimated"])
        n = sorted(ap)
        meas = [k for k in n if not ap[k][1]]
        est = [k for k in n if ap[k][1]]
        if meas:
            ax.loglog(meas, [ap[k][0] for k in meas], "ks-", label="all-pairs (measured)")
        if est:
            ax.loglog(est, [ap[k][0] for k in est], "k:", label="all-pairs (n^2 estimate)")
        ref = sorted((r for r in rows if abs(r["theta"] - 0.3) < 1e-6), key=lambda r: r["particles"])
        if ref:
            n0, t0 = ref[0]["particles"], ref[0]["field_ms"]
            ns = [r["particles"] for r in ref]
            ax.loglog(ns, [t0 * k * math.log2(k) / (n0 * math.log2(n0)) for k in ns], color="grey",
                      lw=3, alpha=0.35, label="N log N (through theta 0.3)")
        dev = rows[0]["device"] if rows else ""
        commit = rows[0]["commit"] if rows else ""
        ax.set_title(f"{label}: {dev}, {commit}\nfield sweep (solid), + build (dashed)", fontsize=9)
        ax.set_xlabel("particles")
        ax.set_ylabel("ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
