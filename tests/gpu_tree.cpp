// CPU vs CUDA agreement of the Barnes-Hut dipole tree (engine/dipole_tree.h): the same tree
// (Morton sort, levels, moments) and traversal on both backends, and a magnetization solve
// through it. Tolerance: 1e-4 of the largest value for the sweeps (float sums in different
// order, rsqrt vs 1/sqrt), 1e-3 for the solved moments. Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "engine/dipole_tree.h"
#include "tests/mag_helpers.h"

using namespace ferro;

TEST(GpuTree, FieldForceAndSolveAgreeWithCpu) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const float s = 1e-3f;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::vector<Vec3> pts;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < 40; ++i)
        pts.push_back({(i + 0.5f + u(rng)) * s, (j + 0.5f + u(rng)) * s, (k + 0.5f + u(rng)) * s});
  // 15,993 particles: on CUDA the full groups take the warp-staged sums, the short last group
  // the plain loops; both must agree with the CPU.
  pts.resize(pts.size() - 7);
  const MagnetSet mags = single_bar({0.02f, 0.02f, -0.012f}, {0.01f, 0.01f, 0.01f}, {0, 0, 9e5f});
  std::vector<Vec3> out[2][4];
  for (int k = 0; k < 2; ++k) {
    const Backend b = k == 0 ? Backend::Cpu : Backend::Cuda;
    SortedCloud cloud(b, pts, 2 * s);
    MagneticsParams P = mag_params(1.5f, s, MagSolver::CG, 1e-5f);
    P.theta = 0.3f;
    MagnetizationSolver sol(P, "tree");
    Buffer<Vec3> m(b, cloud.n), H(b, cloud.n), F(b, cloud.n), Hf(b, cloud.n);
    m.zero();
    sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
    out[k][0] = m.to_host();
    if (k == 1) m.from_host(b, out[0][0]);  // the sweeps from the same moments
    DipoleField_BarnesHut bh(0.3f);
    bh.prepare(cloud.ex, cloud.x.data(), cloud.n);
    bh.field(cloud.ex, cloud.x.data(), m.data(), cloud.n, Hf.data());
    bh.force(cloud.ex, cloud.x.data(), m.data(), cloud.n, F.data());
    out[k][1] = Hf.to_host();
    out[k][2] = F.to_host();
  }
  const double dM = max_rel(out[0][0], out[1][0]), dH = max_rel(out[0][1], out[1][1]),
               dF = max_rel(out[0][2], out[1][2]);
  std::printf("tree cpu vs cuda, %zu particles: M %.2e, field %.2e, force %.2e\n", pts.size(), dM,
              dH, dF);
  EXPECT_LT(dH, 1e-4);
  EXPECT_LT(dF, 1e-4);
  EXPECT_LT(dM, 1e-3);
}
