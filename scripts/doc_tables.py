#!/usr/bin/env python3
"""Tables in the docs that quote measured numbers, generated from their results files in docs/data/.

Each table below is registered with its document, the header row that starts it, the results
file and a row generator. `--check` (CTest DocTables.MatchTheirData) fails when a table in the
document differs from what its data give; `--write` rewrites the tables in place.

  python3 scripts/doc_tables.py --check
  python3 scripts/doc_tables.py --write
"""
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rows(path):
    with open(os.path.join(ROOT, path)) as f:
        return [json.loads(line) for line in f if line.strip()]


def pct(x, digits=1):
    return f"{100 * x:+.{digits}f}%"


KERNEL = {"cubic": "cubic", "wendland": "Wendland"}  # as the tables name them


def short(x):  # 34, 7.6, 0.8
    return f"{x:.0f}" if x >= 10 else f"{x:.1f}"


def support_of(r):  # the command's own argument where the JSON rounded it (2.75 -> 2.8)
    m = re.search(r"\((\S+) ([0-9.]+)", r.get("command", ""))
    return float(m.group(2)) if m else r["support"]


def droplet(data):
    out = []
    for r in rows(data):
        kernel = KERNEL[r["kernel"]]
        r = dict(r, support=support_of(r))
        err = r["max_density_error"] or 0.01
        solver = "DFSPH" if r["solver"] == "dfsph" else f"WCSPH, {100 * err:g}%"
        out.append(f"| {kernel} {r['support']:g} | {r['radius_spacings']:g} | {r['sigma']:.4f} | "
                   f"{solver} | {pct(r['error'])} | {short(r['damping_1_s'])}, "
                   f"{short(r['lamb_damping_1_s'])} |")
    return out


def ambient(data):
    out = []
    for r in rows(data):
        kernel = KERNEL[r["kernel"]]
        s = 0.0005  # tests/droplet_oscillation.h's spacing
        ratio = r["sigma_eff"] / (r["ambient_pressure"] * s)
        edge = " (at the fit's edge: at most)" if r["period_s"] > 1.9 * r["rayleigh_lamb_s"] else ""
        ratio_s = f"{ratio:.2g}" if r["sigma"] == 0 else \
            f"{r['sigma']:g} + {r['sigma_eff'] - r['sigma']:.3f}"
        out.append(f"| {kernel} {r['support']:g} | {r['radius_spacings']:g} | "
                   f"{r['ambient_pressure']:g} | {r['sigma']:g} | "
                   f"{r['sigma_eff']:{'.2g' if r['sigma_eff'] < 0.01 else '.3g'}}{edge} | "
                   f"{ratio_s} | {r['fit_r2']:.2f} |")
    return out


def tension_droplets(data):
    """Droplet periods with and without an ambient pressure, for both WCSPH densities: the
    tension the ambient pressure adds is sigma_eff minus that of the same density without it."""
    rs = rows(data)
    base = {(r["kernel"], r["support"], r["density"]): r["sigma_eff"] for r in rs
            if r["ambient_pressure"] < 0 and "sigma_eff" in r}
    out = []
    for r in rs:
        kernel = KERNEL[r["kernel"]]
        pa = "absent" if r["ambient_pressure"] < 0 else f"{r['ambient_pressure']:g}"
        b = base.get((r["kernel"], r["support"], "summation"))
        added = "-" if r["ambient_pressure"] <= 0 or b is None else \
            f"{(r['sigma_eff'] - b) / (r['ambient_pressure'] * 0.0005):+.2f}"
        out.append(f"| {r['density']} | {kernel} {r['support']:g} | {pa} | {r['sigma_eff']:.3f} | "
                   f"{pct(r['sigma_eff'] / r['sigma'] - 1, 0)} | {added} | {r['fit_r2']:.2f} |")
    return out


def layer_tail(r):
    """The layer sweeps' columns from the exit code on (scripts/layer_sweep.py's measures)."""
    return (f"{r['exit']} | {r['t_s']:.2f} | {r['rho_med_min']:.3f}-{r['rho_med_max']:.3f} | "
            f"{r['vol_min']:.3f}-{r['vol_max']:.3f} | {r['detached_max']} | "
            f"{r['top_rms_mm']:.2f} | {r['top_max_mm']:.1f} | {r['vmax_interior']:.3f} |")


def layer(data):
    return [f"| {r['solver']} | {r['ambient']} | {r['M_over_Mc']:g} | "
            f"{r['ambient_pressure_Pa']:.0f} | {layer_tail(r)}" for r in rows(data)]


def layer_density(data):
    out = []
    for r in rows(data):
        rms = "-" if r["top_rms_mm"] != r["top_rms_mm"] else f"{r['top_rms_mm']:.2f}"
        vmax = f"{r['vmax_interior']:.3f}" if r.get("interior_columns", 1) else "- (interior empty)"
        out.append(
            f"| {r['solver']} | {r['density']} | {r['M_over_Mc']:g} | "
            f"{r['ambient_pressure_Pa']:.0f} | {r['exit']} | {r['t_s']:.2f} | "
            f"{r['rho_med_min']:.3f}-{r['rho_med_max']:.3f} | {r['vol_min']:.3f}-{r['vol_max']:.3f} | "
            f"{r['nn_spacing_median']:.3f} | {r['detached_max']} | {rms} | {r['top_max_mm']:.1f} | "
            f"{vmax} |")
    return out


def layer_force(data, spacing=False):
    """The force route's sweeps; with `spacing`, a column of the run's fluid.spacing (mm)."""
    out = []
    for r in rows(data):
        force = "traction" if any("traction" in kv for kv in r.get("sets", [])) else "kelvin"
        lead = f"| {r['solver']} | "
        if spacing:
            sp = next(float(kv.split("=")[1]) for kv in r["sets"] if kv.startswith("fluid.spacing="))
            lead += f"{1e3 * sp:g} | "
        out.append(f"{lead}{force} | {r['M_over_Mc']:g} | {layer_tail(r)}")
    return out


def layer_force_spacing(data):
    return layer_force(data, spacing=True)


def heap(data):
    out = []
    for r in rows(data):
        out.append(
            f"| {r['force']} | {r['solver']} | {1e3 * r['spacing_m']:g} | {r['analytic_rise_mm']:.2f} | "
            f"{r['centre_rise_mm']:.2f} | {pct(r['centre_rise_mm'] / r['analytic_rise_mm'] - 1)} | "
            f"{r['rms_error_mm']:.2f} |")
    return out


def sig3(x):  # three significant figures, thousands separated: 0.139, 4.50, 45.0, 815, 7,085
    if x >= 1000:
        return f"{x:,.0f}"
    return f"{x:#.3g}".rstrip(".")


def e1(x):  # 1.9e-3
    return f"{x:.1e}".replace("e-0", "e-").replace("e+0", "e")


def tree_cpu(data):
    out = []
    for r in rows(data):
        if r.get("bench") != "tree" or abs(r["theta"] - 0.3) > 1e-9:
            continue
        star = "*" if r["all_pairs_estimated"] else ""
        speed = r["all_pairs_field_ms"] / (r["build_ms"] + r["field_ms"])
        out.append(f"| {r['particles']:,} | {sig3(r['build_ms'])} | {sig3(r['field_ms'])} | "
                   f"{sig3(r['force_ms'])} | {sig3(r['all_pairs_field_ms'])}{star} | {speed:.1f} | "
                   f"{e1(r['field_rel_rms'])} | {e1(r['total_field_rel_rms'])} | "
                   f"{e1(r['force_rel_rms'])} |")
    return out


def accuracy(data):
    """`ferro bench accuracy`'s table (engine/cli/bench_accuracy.cpp writes the same one into
    its accuracy.md), from its accuracy.csv rows kept as JSON lines."""
    def g(v, fmt="%.3g"):
        v = float(v)
        return "nan" if v != v or v in (float("inf"), float("-inf")) else fmt % v
    out = []
    for r in rows(data):
        mm = lambda k: g(1e3 * float(r[k]))
        line = (f"| {r['family']} | `{r['knob']}` | {g(r['wall_s_per_sim_s'])} | {r['steps']} | "
                f"{g(r['field_fixed_rel_rms'])} | {g(r['field_rel_rms'])} | {g(r['compression_max'])} | "
                f"{g(r['density_vs_ref_rms'])} | {mm('height_mean_diff_m')} | {g(r['seed_count'])} "
                f"({g(r['seed_count_diff'], '%+.0f')}) | {mm('seed_mean_dist_m')} | "
                f"{mm('surface_mean_dist_m')} / {mm('surface_hausdorff_m')} | {g(r['volume_rel_diff'])} |")
        if r["status"] != "ok":
            line += f" **{r['status']}**: {r['reason']}"
        out.append(line)
    return out


def accuracy_spikes(data):
    """docs/accuracy.md: `ferro bench accuracy --grid spikes`, the spike modes side by side (its
    accuracy.md's spikes table, with the steps and the mean time step)."""
    def g(v, fmt="%.3g"):
        v = float(v)
        return "nan" if v != v or v in (float("inf"), float("-inf")) else fmt % v
    out = []
    for r in rows(data):
        mode = "physical (reference)" if r["family"] == "reference" else "seeds (`dynamic`, Kelvin)"
        mm = lambda k: g(1e3 * float(r[k]))
        out.append(f"| {mode} | {g(r['wall_s_per_sim_s'])} | {r['steps']} | "
                   f"{g(1e6 * float(r['mean_dt_s']))} | {g(r['seed_count'])} | "
                   f"{g(r['spike_tips'])} ({g(r['spike_tips_interior'])}) | "
                   f"{g(r['spike_six_fraction'], '%.2f')} | {mm('spike_mean_nn_m')} | "
                   f"{mm('hex_spacing_m')} | {mm('spike_mean_height_m')} | {g(r['eps'], '%.3f')} | "
                   f"{mm('fit_height_m')} |")
    return out


def rows_of(data):
    """The rows of one results file or of several, comma-separated, in that order."""
    for path in data.split(","):
        yield from rows(path)


def flat_surface(data):
    """docs/physics.md: scripts/flat_surface_rms.py's resting layer against its plane."""
    out = []
    for r in rows_of(data):
        a, b = r["start"], r["settled"]
        out.append(f"| {r['solver']} | {r['mode']} | {a['rms_spacings']:.4f} | "
                   f"{b['rms_spacings']:.4f} | {b['max_spacings']:.3f} | "
                   f"{b['mean_height_spacings']:.2f} |")
    return out


def sloped_surface(data):
    """docs/physics.md: scripts/flat_surface_rms.py --tilt, the layer settled under leaning
    gravity, its top against a plane and against a cubic."""
    out = []
    for r in rows_of(data):
        a, b = r["start"], r["settled"]
        out.append(f"| {r['tilt_deg']:g} | {r['mode']} | {r['particles']:,} | {a['rms_spacings']:.4f} | "
                   f"{b['rms_spacings']:.4f} | {b['cubic_rms_spacings']:.4f} | "
                   f"{b['max_spacings']:.3f} |")
    return out


def surface_peer(data):
    """docs/benchmarks.md: scripts/bench_surface_peer.py, ferro's surface beside pysplashsurf on
    the same particles (one row per code and size, the files in the order given)."""
    out = []
    for r in rows_of(data):
        n = r["particles"]
        for f in r["ferro"]:
            out.append(f"| {f['commit']} | ferro {f['mode']} | {n:,} | {f['ms_per_frame_median']:.1f} | "
                       f"{f['triangles']:,} | {f['peak_bytes_per_particle']:.0f} |")
        out.append(f"| - | pysplashsurf | {n:,} | **{r['pysplashsurf_ms_median']:.1f}** | "
                   f"{r['pysplashsurf_triangles']:,} | - |")
    return out


def against_one_rank(data):
    """scripts/bench_mpi.sh's rows, each with its stage times (rank 0's, ms per step) and its
    speedup over the one-rank row of its commit (files of several commits: newest first)."""
    rs = list(rows_of(data))
    one = {}
    for r in rs:
        if r["ranks"] == 1:
            one.setdefault(r["commit"], r)
    for r in rs:
        yield r, r["ms_per_step_by_stage_rank0"], one[r["commit"]]["ms_per_step_median"] / r["ms_per_step_median"]


def mpi_cpu(data):
    """docs/benchmarks.md: scripts/bench_mpi.sh, CPU ranks of one host against one rank."""
    out = []
    for r, st, speedup in against_one_rank(data):
        ex = st.get("DomainExchange_MortonSFC", 0.0)
        out.append(f"| {r['commit']} | {r['ranks']} | {r['particles']:,} | {r['ms_per_step_median']:.1f} | "
                   f"{speedup:.2f} | {ex:.2f} | "
                   f"{st['Density_Summation_Tait'] + st['Forces_WCSPH_Becker2007']:.1f} | "
                   f"{st['TimeStep_CFL']:.2f} | {r['mean_ghosts_rank0']:,} |")
    return out


def mpi_cpu_magnets(data):
    """docs/benchmarks.md: scripts/bench_mpi.sh on a magnet case, the far field across ranks."""
    out = []
    for r, st, speedup in against_one_rank(data):
        rn, rp = r.get("let_received_nodes_rank0"), r.get("let_received_particles_rank0")
        let = f"{rn:,} / {rp:,}" if rn is not None else "-"
        out.append(f"| {r['commit']} | {r['ranks']} | `{r['field_method']}` | {r['particles']:,} | "
                   f"{r['ms_per_step_median']:.1f} | {speedup:.2f} | "
                   f"{st['Magnetization_ConjugateGradient']:.1f} | {st['MagneticForce_Kelvin']:.1f} | "
                   f"{st.get('DomainExchange_MortonSFC', 0.0):.2f} | {let} |")
    return out


def tree_error(data):
    """cases/README.md: the tree's error per theta (tests/test_tree.cpp's JSON lines)."""
    by = {(r["cloud"], round(r["theta"], 2)): r for r in rows(data)}
    out = []
    for t in (0.1, 0.2, 0.3, 0.5, 0.7):
        layer, cloud = by[("fluid layer under a dipole", t)], by[("random cube, random moments", t)]
        out.append(f"| {t:g} | {e1(layer['field_rel_rms'])} | {e1(cloud['field_rel_rms'])} | "
                   f"{e1(layer['force_rel_rms'])} |")
    return out


def tree_gpu(data):
    """docs/benchmarks.md: the staged tree on a GPU, one row per size, the thetas side by side."""
    g3 = sig3
    by = {}
    for r in rows(data):
        by.setdefault(r["particles"], []).append(r)
    out = []
    for n, rs in sorted(by.items()):
        rs.sort(key=lambda r: r["theta"])
        col = lambda k, f: " / ".join(f(r[k]) for r in rs)
        ap = rs[0]
        out.append(f"| {n:,} | {col('build_ms', g3)} | {col('field_ms', g3)} | {col('force_ms', g3)} | "
                   f"{col('field_rel_rms', lambda x: f'{x:.1e}')} | "
                   f"{col('force_rel_rms', lambda x: f'{x:.1e}')} | "
                   f"{g3(ap['all_pairs_field_ms'])}{'*' if ap['all_pairs_estimated'] else ''} |")
    return out


def ripple(data):
    return [f"| {1e3 * r['spacing_m']:g} | {r['spacings_per_lambda_c']:.3g} | {r['particles']:,} | "
            f"{1e3 * r['zeta_m']:g} | {r['bulk_M_A_m']:.0f} | {r['r0']:.3f} | {r['theory_dT_Pa']:.1f} | "
            f"{r['dT_Pa']:.1f} | {r['ratio']:.2f} |" for r in rows(data)]


def onset_sweep(data):
    out = []
    for r in rows(data):
        if "summary" in r:
            continue
        out.append(f"| {r['B_over_Bc_theory']:.2f} | {1e3 * r['B_T']:.2f} | "
                   f"{1e3 * r['bulk_B_T']:.2f} | {r['exit']} | {1e3 * r['relief_end_m']:.2f} | "
                   f"{r['growth_rate_1_s']:+.1f} | {r['interior']:.1f} | "
                   f"{1e3 * r['mean_height_m']:.2f} | {1e3 * r['mean_nn_distance_m']:.1f} | "
                   f"{r['six_neighbour_fraction']:.2f} | {r['wall_s']:.0f} |")
    return out


# (document, header row prefix, results file, generator[, the line the table is the first below])
TABLES = [
    ("docs/physics.md", "  | kernel, support | R (spacings) | sigma (N/m) | solver, density error |",
     "docs/data/droplet_oscillation_cpu_4519a80bbe6a.jsonl", droplet),
    ("docs/physics.md", "| kernel, support | R (spacings) | p_a (Pa) | sigma (N/m) | sigma_eff",
     "docs/data/ambient_surface_energy_cpu_7719b2e780ef.jsonl", ambient),
    ("docs/physics.md", "| solver | ambient | M / Mc | p_a (Pa) | exit |",
     "docs/data/layer_sweep_cpu_1dc6ba266ef5.jsonl", layer),
    ("docs/physics.md", "| density | kernel, support | p_a (Pa) | sigma_eff (N/m) |",
     "docs/data/ambient_surface_energy_cpu_a8cc1b655fe3.jsonl", tension_droplets),
    ("docs/physics.md", "| solver | density | M / Mc | p_a (Pa) | exit |",
     "docs/data/layer_sweep_cpu_a8cc1b655fe3.jsonl", layer_density),
    ("docs/physics.md", "| force | solver | spacing (mm) | analytic centre rise (mm) |",
     "docs/data/ferrohydrostatics_cpu_ebb0d43a3dae.jsonl", heap),
    ("docs/physics.md", "| solver | force | M / Mc | exit |",
     "docs/data/layer_sweep_traction_cpu_c5af1d87f0a4.jsonl", layer_force),
    ("docs/physics.md", "| solver | spacing (mm) | force | M / Mc | exit |",
     "docs/data/layer_sweep_traction_1p25mm_cpu_6979e69f1f52.jsonl", layer_force_spacing),
    ("docs/physics.md", "| solver | force (H ramped from 0 over 0.1 s) | M / Mc | exit |",
     "docs/data/layer_sweep_traction_ramp_cpu_1d1c15c52ac8.jsonl", layer_force),
    ("docs/physics.md", "| spacing (mm) | spacings per lambda_c | particles | ripple (mm) |",
     "docs/data/traction_ripple_cpu_ebb0d43a3dae.jsonl", ripple),
    ("docs/physics.md", "| B / Bc (applied) | applied B (mT) | bulk B (mT) | exit |",
     "docs/data/rosensweig_onset_1p25mm_cpu_ebb0d43a3dae.jsonl", onset_sweep),
    ("docs/physics.md", "| solver | mode | RMS at start (spacings) | RMS settled (spacings) |",
     "docs/data/flat_surface_dfsph_cpu_69781dffb95a.jsonl,docs/data/flat_surface_wcsph_cpu_69781dffb95a.jsonl",
     flat_surface),
    ("docs/physics.md", "| tilt (degrees) | mode | particles | RMS at start (spacings) |",
     "docs/data/sloped_surface_cpu_660137e9b366.jsonl", sloped_surface),
    ("docs/benchmarks.md", "| particles | build | field | force | all-pairs field | speedup",
     "docs/data/tree_cpu_0cbab79.jsonl", tree_cpu),
    ("docs/benchmarks.md", "| particles | build | field | force | field error | force error | all-pairs field |",
     "docs/data/tree_h100_c406a9d.jsonl", tree_gpu),
    ("docs/accuracy.md", "| family | knob | s/sim s | steps | field rel RMS (fixed config) |",
     "docs/data/accuracy_magnet_below_cpu_1d1c15c52ac8.jsonl", accuracy, "## magnet_below on the CPU"),
    ("docs/accuracy.md", "| mode | s/sim s | steps | mean dt (us) | seeds | tips (interior) |",
     "docs/data/accuracy_spikes_magnet_below_2mm_cpu_6e9084dcb059.jsonl", accuracy_spikes,
     "### magnet_below at 2 mm on the CPU"),
    ("docs/benchmarks.md", "| commit | code | particles | ms/frame | triangles | bytes/particle |",
     "docs/data/surface_peer_cpu_e2b38e061370.jsonl,docs/data/surface_peer_cpu_cd76ea61b3fa.jsonl",
     surface_peer),
    ("docs/benchmarks.md", "| commit | ranks | particles | wall ms/step | vs 1 rank | exchange |",
     "docs/data/mpi_cpu_929183ca9be0.jsonl", mpi_cpu),
    ("docs/benchmarks.md", "| commit | ranks | far field | particles | wall ms/step | vs 1 rank (tree) |",
     "docs/data/mpi_cpu_magnets_382502be99d0.jsonl,docs/data/mpi_cpu_magnets_f24211e14151.jsonl",
     mpi_cpu_magnets),
    ("cases/README.md", "| theta | fluid layer under a magnet | random cloud | force (layer) |",
     "docs/data/tree_error_cpu_6979e69f1f52.jsonl", tree_error),
]


def table_span(lines, header, after=None):
    """Index of the header row and one past the table's last row; with `after`, the first such
    header below the one line that starts with it (a document with several tables alike)."""
    lo = 0
    if after:
        marks = [i for i, l in enumerate(lines) if l.startswith(after)]
        if len(marks) != 1:
            raise SystemExit(f"doc_tables.py: anchor {after!r} found {len(marks)} times")
        lo = marks[0]
    starts = [i for i, l in enumerate(lines) if i > lo and l.startswith(header)]
    if after:
        starts = starts[:1]
    if len(starts) != 1:
        raise SystemExit(f"doc_tables.py: header {header!r} found {len(starts)} times")
    i = starts[0] + 2  # header, separator
    indent = lines[starts[0]][:len(lines[starts[0]]) - len(lines[starts[0]].lstrip())]
    j = i
    while j < len(lines) and lines[j].startswith(indent + "|"):
        j += 1
    return i, j, indent


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "--check"
    bad = 0
    for doc, header, data, gen, *after in TABLES:
        path = os.path.join(ROOT, doc)
        lines = open(path).read().split("\n")
        i, j, indent = table_span(lines, header, *after)
        want = [indent + r for r in gen(data)]
        have = lines[i:j]
        if have != want:
            if mode == "--write":
                lines[i:j] = want
                open(path, "w").write("\n".join(lines))
                print(f"doc_tables.py: rewrote the table of {data} in {doc}")
            else:
                bad += 1
                print(f"doc_tables.py: {doc}: the table after {header.strip()!r} differs from {data}:")
                for h, w in zip(have + [""] * len(want), want + [""] * len(have)):
                    if h != w:
                        print(f"  doc:  {h}\n  data: {w}")
        else:
            print(f"doc_tables.py: {doc}: {len(want)} rows match {data}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
