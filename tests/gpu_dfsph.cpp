// CPU vs CUDA with [sph] solver = "dfsph": the same short dam break (with surface tension, so
// the shared non-pressure stages run too) on both backends. DFSPH's solves stop at a
// tolerance, so an iteration more or less on one backend (reductions in another order) moves
// the flow by far more than rounding: on the CPU alone, gravity changed by 1e-6 moves a
// particle by up to 4e-5 m after 10 steps and 1.6e-2 m after 100 (measured). The stated
// tolerance is therefore relative to that envelope, measured in the test: after 50 steps the
// CUDA run's mean and max position differences from the CPU run stay within 10 times the
// CPU's own under the 1e-6 perturbation. Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
struct Diff {
  double max = 0, mean = 0, rho_max = 0;
};
Diff diff(const Simulation& a, const Simulation& b) {
  const auto xa = a.positions(), xb = b.positions();
  const auto ra = a.densities(), rb = b.densities();
  Diff d;
  for (size_t i = 0; i < xa.size(); ++i) {
    const double e = norm(xa[i] - xb[i]);
    d.max = std::max(d.max, e);
    d.mean += e / xa.size();
    d.rho_max = std::max<double>(d.rho_max, std::abs(ra[i] - rb[i]) / ra[i]);
  }
  return d;
}
}  // namespace

TEST(BackendAgreement, DfsphDamBreakCpuVsCuda) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const double s = 0.01;
  Case c = water_case({0, 0, 0}, {0.4, 0.1, 0.3}, s);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.1, 0.24}));
  c.fluid.surface_tension = 0.07;
  c.sph.solver = "dfsph";
  Case c2 = c;
  c2.gravity[2] *= 1 + 1e-6;
  Simulation cpu(c, Backend::Cpu), cpu2(c2, Backend::Cpu), gpu(c, Backend::Cuda);
  ASSERT_EQ(cpu.fluid_count(), gpu.fluid_count());
  for (int i = 0; i < 50; ++i) {
    cpu.step(1.0);
    cpu2.step(1.0);
    gpu.step(1.0);
  }
  EXPECT_NEAR(cpu.time(), gpu.time(), 1e-3 * cpu.time());
  const Diff env = diff(cpu, cpu2), d = diff(cpu, gpu);
  const DfsphState &dc = *cpu.dfsph(), &dg = *gpu.dfsph();
  std::printf(
      "dfsph after 50 steps (t = %.4f s): cpu vs cuda max |dx| %.3e m, mean %.3e m, max "
      "drho/rho %.3e; cpu vs cpu with g (1 + 1e-6): %.3e, %.3e, %.3e; density iterations "
      "%lld vs %lld, divergence %lld vs %lld\n",
      cpu.time(), d.max, d.mean, d.rho_max, env.max, env.mean, env.rho_max,
      dc.density.total_iterations, dg.density.total_iterations, dc.divergence.total_iterations,
      dg.divergence.total_iterations);
  EXPECT_LT(d.mean, 10 * env.mean + 1e-7);
  EXPECT_LT(d.max, 10 * env.max + 1e-6);
  EXPECT_LT(d.rho_max, 10 * env.rho_max + 1e-4);
  EXPECT_EQ(dg.density.unconverged, 0);
  EXPECT_LE(dg.density.max_error, c.sph.density_tolerance);
}
