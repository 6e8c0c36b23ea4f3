// CPU vs CUDA: the spike mapping (refinement marks and displacement run on the backend) gives
// the same mesh. Stated tolerance: the same triangles, vertex positions within 1e-7 m (float
// cos/sqrt differ by an ulp or two between the backends). Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/stages/spikes.h"
#include "engine/surface.h"

using namespace ferro;

TEST(GpuSpikes, MappingAgreesWithCpu) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  // A flat 40 x 40 mm sheet of 0.5 mm cells (two triangles each), seeds 4 mm apart on top.
  const int N = 81;
  const float h = 5e-4f;
  SurfaceMesh base;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      base.vertex.push_back({i * h, j * h, 0});
      base.normal.push_back({0, 0, 1});
    }
  for (int j = 0; j + 1 < N; ++j)
    for (int i = 0; i + 1 < N; ++i) {
      const int a = j * N + i, b = a + 1, c = a + N, d = c + 1;
      base.tri.insert(base.tri.end(), {a, b, d, a, d, c});
    }
  std::vector<SpikeSeed> seeds;
  for (float y = 0.004f; y < 0.037f; y += 0.0035f)
    for (float x = 0.004f; x < 0.037f; x += 0.004f) {
      SpikeSeed s;
      s.x = {x, y, 0};
      s.C0 = 4e-4f;
      s.d = 0.004f;
      seeds.push_back(s);
    }
  SurfaceMesh m[2] = {base, base};
  for (int k = 0; k < 2; ++k) {
    const Exec ex{k ? Backend::Cuda : Backend::Cpu};
    refine_near_spikes(m[k], seeds, 16, nullptr, 10, ex);
    displace_spikes(m[k], seeds, nullptr, ex);
  }
  ASSERT_EQ(m[0].tri, m[1].tri);
  ASSERT_EQ(m[0].vertex.size(), m[1].vertex.size());
  double worst = 0;
  for (size_t i = 0; i < m[0].vertex.size(); ++i)
    worst = std::max(worst, double(norm(m[0].vertex[i] - m[1].vertex[i])));
  std::printf("spike mapping cpu vs cuda: %zu triangles, max vertex difference %.3e m\n",
              m[0].triangles(), worst);
  EXPECT_LT(worst, 1e-7);
}
