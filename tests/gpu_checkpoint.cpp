// A run restored from a checkpoint continues like the uninterrupted one, on CUDA too (stated
// tolerance: positions within 1e-6 m after 100 more steps; measured and printed). The same
// check on the CPU runs in CI (bit-identical; tests/test_checkpoint.cpp through the CLI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
double resume_difference(Backend b, const Case& c) {
  Simulation a(c, b), part(c, b);
  for (int i = 0; i < 150; ++i) a.step(1.0);
  for (int i = 0; i < 50; ++i) part.step(1.0);
  const CheckpointData d = part.checkpoint();
  Simulation resumed(c, b);
  resumed.restore(d);
  for (int i = 0; i < 100; ++i) resumed.step(1.0);
  EXPECT_EQ(resumed.steps(), a.steps());
  EXPECT_DOUBLE_EQ(resumed.time(), a.time());
  const auto xa = a.positions(), xr = resumed.positions();
  double dmax = 0;
  for (size_t i = 0; i < xa.size(); ++i) dmax = std::max<double>(dmax, norm(xa[i] - xr[i]));
  return dmax;
}
}  // namespace

TEST(GpuCheckpoint, RestoredRunMatchesUninterrupted) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  Case c = water_case({0, 0, 0}, {0.4, 0.1, 0.3}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.1, 0.24}));
  c.fluid.surface_tension = 0.07;
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.3, 0.05, -0.05};
  m.moment = {0, 0, 20.0};
  c.magnets.push_back(m);
  c.magnetics.update_every = 3;
  const double d = resume_difference(Backend::Cuda, c);
  std::printf("cuda: restored vs uninterrupted after 100 more steps: max |dx| = %.3e m\n", d);
  EXPECT_LT(d, 1e-6);
}
