// CPU vs CUDA: the colour field of the surface reconstruction (the part that runs on the
// backend) agrees to float rounding, and the extracted meshes have the same triangle count.
// Stated tolerance: 1e-5 of the field's maximum. Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/surface.h"
#include "tests/mag_helpers.h"

using namespace ferro;

TEST(GpuSurface, ColourFieldAndMeshAgreeWithCpu) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const float s = 1e-3f;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.012f, s);
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  SurfaceMesh mesh[2];
  std::vector<float> field[2];
  const Vec3 lo{-0.016f, -0.016f, -0.016f};
  const int dims[3] = {65, 65, 65};
  for (int k = 0; k < 2; ++k) {
    const Backend b = k ? Backend::Cuda : Backend::Cpu;
    SortedCloud cloud(b, pts, K.H);
    Buffer<float> rho(b, cloud.n);
    rho.from_host(b, std::vector<float>(cloud.n, 1000.0f));
    field[k] =
        colour_field(cloud.ex, cloud.view(), rho.data(), 1000 * s * s * s, K, lo, 0.5f * s, dims);
    mesh[k] = reconstruct_surface(cloud.ex, cloud.view(), cloud.x.data(), rho.data(), cloud.n,
                                  1000 * s * s * s, K, 0.5f * s, 0.5f);
  }
  double dmax = 0, fmax = 0;
  for (size_t i = 0; i < field[0].size(); ++i) {
    dmax = std::max<double>(dmax, std::abs(field[0][i] - field[1][i]));
    fmax = std::max<double>(fmax, field[0][i]);
  }
  std::printf("colour field cpu vs cuda: max diff %.3e of max %.3f; triangles %zu / %zu\n", dmax,
              fmax, mesh[0].triangles(), mesh[1].triangles());
  EXPECT_LT(dmax, 1e-5 * fmax);
  EXPECT_NEAR(double(mesh[1].triangles()), double(mesh[0].triangles()), 1e-3 * mesh[0].triangles());
  EXPECT_NEAR(mesh[1].volume(), mesh[0].volume(), 1e-4 * mesh[0].volume());
}
