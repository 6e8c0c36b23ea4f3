// CPU vs CUDA with [sph] solver = "dfsph": the same short dam break (with surface tension, so
// the shared non-pressure stages run too) on both backends. The solves' iteration counts
// depend on reductions whose order differs between backends, so one step may iterate once
// more on one of them; stated tolerance after 100 steps (0.1 s): max position difference
// below 1% of the spacing, densities within 0.1%, the same step count. Skipped without a CUDA
// device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/sim_helpers.h"

using namespace ferro;

TEST(BackendAgreement, DfsphDamBreakCpuVsCuda) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const double s = 0.01;
  Case c = water_case({0, 0, 0}, {0.4, 0.1, 0.3}, s);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.1, 0.24}));
  c.fluid.surface_tension = 0.07;
  c.sph.solver = "dfsph";
  Simulation cpu(c, Backend::Cpu), gpu(c, Backend::Cuda);
  ASSERT_EQ(cpu.fluid_count(), gpu.fluid_count());
  for (int i = 0; i < 100; ++i) {
    cpu.step(1.0);
    gpu.step(1.0);
  }
  EXPECT_NEAR(cpu.time(), gpu.time(), 1e-3 * cpu.time());
  const auto xc = cpu.positions(), xg = gpu.positions();
  const auto rc = cpu.densities(), rg = gpu.densities();
  double dmax = 0, rmax = 0;
  for (size_t i = 0; i < xc.size(); ++i) {
    dmax = std::max<double>(dmax, norm(xc[i] - xg[i]));
    rmax = std::max<double>(rmax, std::abs(rc[i] - rg[i]) / rc[i]);
  }
  const DfsphState &dc = *cpu.dfsph(), &dg = *gpu.dfsph();
  std::printf(
      "dfsph cpu vs cuda after 100 steps (t = %.4f s): max |dx| = %.3e m, max drho/rho = "
      "%.3e; density iterations %lld vs %lld, divergence %lld vs %lld\n",
      cpu.time(), dmax, rmax, dc.density.total_iterations, dg.density.total_iterations,
      dc.divergence.total_iterations, dg.divergence.total_iterations);
  EXPECT_LT(dmax, 0.01 * s);
  EXPECT_LT(rmax, 1e-3);
  EXPECT_EQ(dg.density.unconverged, 0);
  EXPECT_LE(dg.density.max_error, c.sph.density_tolerance);
}
