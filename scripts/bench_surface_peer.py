#!/usr/bin/env python3
"""Surface reconstruction on the CPU: ferro (isotropic and anisotropic) against pysplashsurf.

Both get the same particle set (engine/cli/bench_surface.cpp builds it, this script rebuilds it bit
for bit in numpy): nx x nx x 2nx lattice cell centres at s = 0.01 m, each coordinate moved by
0.25 s (2u - 1), u from splitmix64(3 index + axis). The same kernel support (2 s: splashsurf's
smoothing_length = s, its compact support is twice that), the same marching-cubes cube
(0.5 s), the same iso level (0.5 of the colour field sum (m/rho) W), rest density 1000, and a
particle radius r whose ball has the volume s^3 (splashsurf derives the mass from it).
pysplashsurf 0.14.1 reads smoothing_length and cube_size in multiples of particle_radius,
although its docstring says absolute units: absolute values (0.01, 0.005) gave a mesh of tiny
spheres around isolated particles (densities 2.5e9 kg/m^3, area 0.002 m^2 instead of 1.38), so
they are passed as s / r and 0.5 s / r. Area and volume of both meshes are printed as a check.

Run in one go on one machine:
  python3 -m venv .venv-surf && .venv-surf/bin/pip install pysplashsurf numpy
  .venv-surf/bin/python scripts/bench_surface_peer.py --ferro build/ferro --particles 250000
Prints medians over --reps frames (after one warm-up each), the device, the commit, particle
counts, ms per frame, triangles, and bytes per particle (ferro: peak allocation of the
reconstruction; pysplashsurf: growth of the process's peak RSS, an upper bound).
"""
import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import time

import numpy as np

M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def splitmix64(x):
    with np.errstate(over="ignore"):
        z = x + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def particles(n_req, s):
    nx = max(2, int(round((n_req / 2.0) ** (1.0 / 3.0))))
    k, j, i = np.meshgrid(np.arange(2 * nx), np.arange(nx), np.arange(nx), indexing="ij")
    lat = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1).astype(np.float64)
    idx = np.arange(lat.shape[0], dtype=np.uint64)
    out = np.empty_like(lat, dtype=np.float32)
    for a in range(3):
        u = (splitmix64(np.uint64(3) * idx + np.uint64(a)) >> np.uint64(11)).astype(np.float64)
        u *= 2.0**-53
        out[:, a] = ((lat[:, a] + 0.5 + 0.25 * (2 * u - 1)) * s).astype(np.float32)
    return out


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ferro", default="build/ferro")
    ap.add_argument("--particles", type=int, nargs="+", default=[250000])
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    import pysplashsurf

    s = 0.01
    print(f"# device: {cpu_name()}, {os.cpu_count()} cores; pysplashsurf "
          f"{getattr(pysplashsurf, '__version__', '0.14.1.0')}")
    for n_req in a.particles:
        pts = particles(n_req, s)
        n = pts.shape[0]
        # ferro: its own bench (same particle set), CPU backend.
        out = subprocess.run([a.ferro, "bench", "--surface", "--backend", "cpu", "--particles",
                              str(n_req), "--steps", str(a.reps)], check=True,
                             capture_output=True, text=True).stdout
        rows = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
        for r in rows:
            assert r["particles"] == n, (r["particles"], n)
        # pysplashsurf, same parameters.
        radius = s * (3.0 / (4.0 * np.pi)) ** (1.0 / 3.0)
        kw = dict(particle_radius=radius, rest_density=1000.0, smoothing_length=s / radius,
                  cube_size=0.5 * s / radius, iso_surface_threshold=0.5, multi_threading=True)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        rec = pysplashsurf.reconstruct_surface(pts, **kw)  # warm-up
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        ms = []
        for _ in range(a.reps):
            t0 = time.perf_counter()
            rec = pysplashsurf.reconstruct_surface(pts, **kw)
            ms.append(1e3 * (time.perf_counter() - t0))
        v = np.asarray(rec.mesh.vertices, dtype=np.float64)
        t = np.asarray(rec.mesh.triangles)
        tris = t.shape[0]
        e1, e2 = v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]
        area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1).sum()
        vol = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
        commit = rows[0]["commit"] if rows else "?"
        print(f"{'code':<22} {'particles':>10} {'ms/frame':>10} {'triangles':>10} "
              f"{'area m^2':>9} {'volume m^3':>11} {'bytes/particle':>15} commit")
        for r in rows:
            print(f"{'ferro ' + r['mode']:<22} {n:>10} {r['ms_per_frame_median']:>10.1f} "
                  f"{r['triangles']:>10} {r['area']:>9.4f} {r['volume']:>11.5f} "
                  f"{r['peak_bytes_per_particle']:>15.1f} {commit}")
        print(f"{'pysplashsurf':<22} {n:>10} {statistics.median(ms):>10.1f} {tris:>10} "
              f"{area:>9.4f} {vol:>11.5f} {max(0, rss1 - rss0) / n:>15.1f} -")
        print(f"# particle volume N s^3 = {n * s**3:.5f} m^3")
        print(json.dumps({"bench": "surface_peer", "particles": n, "reps": a.reps,
                          "pysplashsurf_ms_median": statistics.median(ms),
                          "pysplashsurf_triangles": tris, "pysplashsurf_area": area,
                          "pysplashsurf_volume": vol, "ferro": rows}))


if __name__ == "__main__":
    main()
