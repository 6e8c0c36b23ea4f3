// `ferro bench --surface`: surface reconstruction (colour field + iso-extraction + the mesh's
// download) of a jittered dam-break block, isotropic and anisotropic, per backend.
// The particle set (scripts/bench_surface_peer.py builds the same one for pysplashsurf): a
// lattice of nx x nx x 2nx cell centres at s = 0.01 m (nx = round((N/2)^(1/3))), each
// coordinate moved by 0.25 s (2u - 1), u from splitmix64 of (3 index + axis); rho = 1000,
// m = rho s^3, cubic spline of support 2 s, cube 0.5 s, iso 0.5.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/cli/bench.h"
#include "engine/neighbor_search.h"
#include "engine/stages/spikes.h"
#include "engine/state.h"
#include "engine/surface.h"
#include "git_rev.h"

namespace ferro {

namespace {
uint64_t splitmix64(uint64_t x) {
  uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

std::vector<Vec3> surface_bench_particles(long particles, float s) {
  const long nx = std::max(2L, std::lround(std::cbrt(particles / 2.0)));
  std::vector<Vec3> p;
  p.reserve(size_t(nx * nx * 2 * nx));
  uint64_t idx = 0;
  for (long k = 0; k < 2 * nx; ++k)
    for (long j = 0; j < nx; ++j)
      for (long i = 0; i < nx; ++i, ++idx) {
        float c[3] = {float(i), float(j), float(k)};
        for (int a = 0; a < 3; ++a) {
          const double u = double(splitmix64(3 * idx + a) >> 11) * 0x1.0p-53;
          c[a] = float((c[a] + 0.5 + 0.25 * (2 * u - 1)) * s);
        }
        p.push_back({c[0], c[1], c[2]});
      }
  return p;
}

int run_bench_surface(const BenchOptions& o) {
  const std::vector<Backend> backends = bench_backends(o.backend);
  const float s = 0.01f, rho0 = 1000;
  std::printf("%-6s %-28s %-11s %10s %9s %10s %10s %14s %10s\n", "backend", "device", "mode",
              "particles", "grid", "ms/frame", "triangles", "bytes/particle", "commit");
  for (Backend b : backends)
    for (long n_req : o.particles) {
      const std::vector<Vec3> pts = surface_bench_particles(n_req, s);
      const int n = int(pts.size());
      for (double sup : o.support) {
        const SphKernel K = SphKernel::make(KernelType::Cubic, float(sup) * s);
        Exec ex{b};
        Vec3 lo = pts[0], hi = pts[0];
        for (const Vec3& p : pts) {
          lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
          hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
        }
        // The particles sorted by cells of H, as a simulation holds them.
        SortedGrid grid;
        grid.params = make_grid(lo - Vec3{K.H, K.H, K.H}, hi + Vec3{K.H, K.H, K.H}, K.H, 1);
        Buffer<Vec3> raw, x(b, n);
        raw.from_host(b, pts);
        sort_by_cell(ex, grid, raw.data(), n);
        gather(ex, grid.perm.data(), raw.data(), x.data(), n);
        Buffer<float> rho(b, n);
        rho.from_host(b, std::vector<float>(n, rho0));
        const float mass = rho0 * s * s * s;
        // Spikes for the "+spikes" row: seeds on a hexagonal lattice of spacing d = 12 s over
        // the block's top, C0 = s, along +z (the mapping of Sec. 3.2 at the usual density).
        std::vector<SpikeSeed> seeds;
        const float d = 12 * s;
        for (int q = 0;; ++q) {
          const float y = lo.y + 0.5f * d + q * 0.8660254f * d;
          if (y > hi.y) break;
          for (float xx = lo.x + 0.5f * d + (q % 2) * 0.5f * d; xx < hi.x; xx += d) {
            SpikeSeed sd;
            sd.x = {xx, y, hi.z};
            sd.C0 = s;
            sd.d = d;
            seeds.push_back(sd);
          }
        }
        for (int pass = 0; pass < 3; ++pass) {
          const bool spikes = pass == 2;
          const SurfaceMode mode = pass == 1 ? SurfaceMode::Anisotropic : SurfaceMode::Isotropic;
          SurfaceOptions so;
          so.mode = mode;
          so.cube = 0.5f * s;
          so.iso = default_surface_iso(mode);
          const size_t base = mem::bytes_in_use(b);
          mem::reset_peak_bytes(b);
          SurfaceMesh m = reconstruct_surface(ex, grid.view(x.data()), x.data(), rho.data(), n,
                                              mass, K, so);  // warm-up
          const size_t peak = mem::peak_bytes(b) - base;
          const int reps = std::max(1, o.steps);
          const std::vector<double> ms = timed_ms(b, reps, [&] {
            m = reconstruct_surface(ex, grid.view(x.data()), x.data(), rho.data(), n, mass, K, so);
            if (spikes) {
              refine_near_spikes(m, seeds, 16, nullptr, 10, ex);
              displace_spikes(m, seeds, nullptr, ex);
            }
          });
          const double med = ms[ms.size() / 2];
          const char* mn = spikes ? "iso+spikes"
                                  : (mode == SurfaceMode::Isotropic ? "isotropic" : "anisotropic");
          const Vec3 ext = hi - lo;
          const double pad = 2 * (K.H + so.cube);
          const long nodes = long(std::ceil((ext.x + pad) / so.cube) + 1) *
                             long(std::ceil((ext.y + pad) / so.cube) + 1) *
                             long(std::ceil((ext.z + pad) / so.cube) + 1);
          std::printf("%-6s %-28.28s %-11s %10d %9.2e %10.2f %10zu %14.1f %10s\n", backend_name(b),
                      device_name(b).c_str(), mn, n, double(nodes), med, m.triangles(),
                      double(peak) / n, FERRO_GIT_REV);
          std::printf(
              "{\"bench\":\"surface\",\"backend\":\"%s\",\"device\":\"%s\",\"mode\":\"%s\","
              "\"particles\":%d,\"support\":%g,\"cube\":%g,\"grid_nodes\":%ld,\"reps\":%d,"
              "\"ms_per_frame_median\":%.3f,\"ms_min\":%.3f,\"ms_max\":%.3f,\"triangles\":%zu,"
              "\"vertices\":%zu,\"area\":%.6e,\"volume\":%.6e,\"peak_bytes_per_particle\":%.1f,"
              "\"commit\":\"%s\"}\n",
              backend_name(b), device_name(b).c_str(), mn, n, sup, 0.5, nodes, reps, med,
              ms.front(), ms.back(), m.triangles(), m.vertex.size(), m.area(), m.volume(),
              double(peak) / n, FERRO_GIT_REV);
          std::fflush(stdout);
        }
      }
    }
  return 0;
}

}  // namespace ferro
