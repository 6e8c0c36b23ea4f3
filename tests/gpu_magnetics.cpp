// CPU vs CUDA agreement of the magnetics: the all-pairs sweeps, the magnetization solve (H, M)
// and the force, on a lattice block over a bar magnet. Stated tolerances: sweeps within 1e-4
// of the largest value (float sums in different order, rsqrt vs 1/sqrt), solved M and force
// within 1e-3. Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/mag_helpers.h"

using namespace ferro;

namespace {
std::vector<Vec3> block(int nx, int ny, int nz, float s) {
  std::vector<Vec3> p;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) p.push_back({(i + 0.5f) * s, (j + 0.5f) * s, (k + 0.5f) * s});
  return p;
}
MagnetSet bar_below(float L) {
  return single_bar({0.5f * L, 0.5f * L, -0.3f * L}, {0.3f * L, 0.3f * L, 0.25f * L}, {0, 0, 9e5f});
}
}  // namespace

TEST(GpuMagnetics, SweepsSolveAndForceAgreeWithCpu) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const float s = 1e-3f;
  const std::vector<Vec3> pts = block(30, 30, 12, s);  // 10800 particles: several GPU tiles
  const MagnetSet mags = bar_below(30 * s);
  std::vector<Vec3> res[2][4];
  SolveResult sr[2];
  for (int k = 0; k < 2; ++k) {
    const Backend b = k == 0 ? Backend::Cpu : Backend::Cuda;
    SortedCloud cloud(b, pts, 2 * s);
    MagnetizationSolver sol(mag_params(2.0f, s, MagSolver::CG, 1e-5f), "all_pairs");
    Buffer<Vec3> m(b, cloud.n), H(b, cloud.n), F(b, cloud.n), Hf(b, cloud.n);
    m.zero();
    sr[k] = sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
    sol.force(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), F.data());
    res[k][0] = H.to_host();
    res[k][1] = m.to_host();
    res[k][2] = F.to_host();
    // The raw far-field sweep of the CPU's solution (same input on both backends).
    if (k == 1) m.from_host(b, res[0][1]);
    DipoleField_AllPairs ap;
    ap.field(cloud.ex, cloud.x.data(), m.data(), cloud.n, Hf.data());
    res[k][3] = Hf.to_host();
  }
  const double dH = max_rel(res[0][0], res[1][0]), dM = max_rel(res[0][1], res[1][1]);
  const double dF = max_rel(res[0][2], res[1][2]), dS = max_rel(res[0][3], res[1][3]);
  std::printf("cpu vs cuda, %zu particles: iterations %d / %d, residual %.2e / %.2e\n", pts.size(),
              sr[0].iterations, sr[1].iterations, sr[0].residual, sr[1].residual);
  std::printf("max relative difference: sweep %.2e, H %.2e, M %.2e, force %.2e\n", dS, dH, dM, dF);
  EXPECT_TRUE(sr[0].converged);
  EXPECT_TRUE(sr[1].converged);
  EXPECT_LT(dS, 1e-4);
  EXPECT_LT(dH, 1e-3);
  EXPECT_LT(dM, 1e-3);
  EXPECT_LT(dF, 1e-3);
}
