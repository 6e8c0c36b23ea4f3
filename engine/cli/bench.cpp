#include "engine/cli/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "engine/cli/run.h"
#include "engine/simulation.h"
#include "git_rev.h"  // FERRO_GIT_REV, written at build time

namespace ferro {

// The benchmark scene (scripts/bench_splishsplash.py builds the same one for SPlisHSPlasH):
// a water column of nx x nx x 2nx particles at spacing s = 0.01 m in the corner of a tank
// 4 a long, a deep and 3 a high (a = nx s), gravity -z, released at t = 0.
Case dam_break_bench_case(long particles, double support, const std::string& kernel) {
  Case c;
  c.name = "bench_dam_break";
  const double s = 0.01;
  const long nx = std::max(2L, std::lround(std::cbrt(particles / 2.0)));
  const double a = nx * s;
  c.domain.min = {0, 0, 0};
  c.domain.max = {4 * a, a, 3 * a};
  c.fluid.spacing = s;
  c.fluid.density = 1000;
  c.fluid.viscosity = 1e-3;
  FluidBlock b;
  b.min = {0, 0, 0};
  b.max = {a, a, 2 * a};
  c.fluid.blocks.push_back(b);
  c.sph.support = support;
  c.sph.kernel = kernel;
  c.time.dt_max = 1e-3;
  return c;
}

std::vector<Backend> bench_backends(const std::string& name) {
  if (!name.empty()) return {resolve_backend(name)};
  std::vector<Backend> b{Backend::Cpu};
  if (cuda_available()) b.push_back(Backend::Cuda);
  return b;
}

int run_bench(const BenchOptions& o) {
  const std::vector<Backend> backends = bench_backends(o.backend);
  std::printf("%-6s %-28s %-8s %10s %8s %10s %12s %14s %10s\n", "backend", "device", "support",
              "particles", "nbrs", "ms/step", "p-steps/s", "bytes/particle", "commit");
  for (Backend b : backends)
    for (double sup : o.support)
      for (long n : o.particles) {
        Simulation sim(dam_break_bench_case(n, sup, o.kernel), b);
        for (int i = 0; i < o.warmup; ++i) sim.step(1e9);
        const std::vector<double> ms = timed_ms(b, o.steps, [&] { sim.step(1e9); });
        const double med = ms[ms.size() / 2];
        const int nf = sim.fluid_count();
        const double nbrs = 4.0 / 3.0 * 3.14159265 * std::pow(sup, 3);  // lattice estimate
        const double bpp = double(sim.device_bytes()) / std::max(1, nf);
        std::string stages;
        for (const StageTiming& t : sim.timings()) {
          char buf[128];
          std::snprintf(buf, sizeof buf, "%s\"%s\":%.4f", stages.empty() ? "" : ",", t.name.c_str(),
                        1e3 * t.seconds / std::max(1LL, t.calls));
          stages += buf;
        }
        std::printf("%-6s %-28.28s %-8.2f %10d %8.0f %10.3f %12.3e %14.1f %10s\n", backend_name(b),
                    device_name(b).c_str(), sup, nf, nbrs, med, nf / (med * 1e-3), bpp,
                    FERRO_GIT_REV);
        std::printf(
            "{\"backend\":\"%s\",\"device\":\"%s\",\"support\":%g,\"particles\":%d,"
            "\"boundary\":%d,\"steps\":%d,\"ms_per_step_median\":%.4f,\"ms_min\":%.4f,"
            "\"ms_max\":%.4f,\"particle_steps_per_s\":%.4e,\"bytes_per_particle\":%.1f,"
            "\"commit\":\"%s\",\"stage_ms_mean\":{%s}}\n",
            backend_name(b), device_name(b).c_str(), sup, nf, sim.boundary_count(), o.steps, med,
            ms.front(), ms.back(), nf / (med * 1e-3), bpp, FERRO_GIT_REV, stages.c_str());
        std::fflush(stdout);
      }
  return 0;
}

}  // namespace ferro
