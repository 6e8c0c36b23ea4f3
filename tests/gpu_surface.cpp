// CPU vs CUDA for the surface reconstruction: the colour fields agree to float rounding and the
// meshes match (isotropic, anisotropic); the extraction of one host field gives the same
// triangles in the same order on both backends. Skipped without a CUDA device.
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

TEST(GpuSurface, ExtractionIsTheSameMeshOnBothBackends) {
  // The same host field extracted on the CPU and on CUDA: the same triangles (vertex ids) in
  // the same order, vertices within float rounding (1e-6 of the grid's extent).
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const int dims[3] = {48, 40, 44};
  const float cube = 1e-3f;
  const Vec3 lo{-0.024f, -0.02f, -0.022f};
  std::vector<float> f(size_t(dims[0]) * dims[1] * dims[2]);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) {
        const Vec3 p{lo.x + i * cube, lo.y + j * cube, lo.z + k * cube};
        // Two overlapping blobs and a wavy term: saddles and every tetrahedron case.
        f[(size_t(k) * dims[1] + j) * dims[0] + i] =
            std::exp(-norm2(p - Vec3{0.006f, 0, 0}) / 6e-5f) +
            std::exp(-norm2(p + Vec3{0.006f, 0, 0}) / 5e-5f) + 0.05f * std::sin(900 * p.y);
      }
  const SurfaceMesh a = extract_isosurface(f, lo, cube, dims, 0.4f);
  Buffer<float> fd;
  fd.from_host(Backend::Cuda, f);
  const SurfaceMesh b = extract_isosurface(Exec{Backend::Cuda}, fd.data(), lo, cube, dims, 0.4f);
  ASSERT_GT(a.triangles(), 1000u);
  ASSERT_EQ(a.tri.size(), b.tri.size());
  ASSERT_EQ(a.vertex.size(), b.vertex.size());
  EXPECT_TRUE(a.tri == b.tri);
  double dx = 0, dn = 0;
  for (size_t v = 0; v < a.vertex.size(); ++v) {
    dx = std::max<double>(dx, norm(a.vertex[v] - b.vertex[v]));
    dn = std::max<double>(dn, norm(a.normal[v] - b.normal[v]));
  }
  std::printf("extraction cpu vs cuda: %zu triangles, max vertex diff %.3e m, normal %.3e\n",
              a.triangles(), dx, dn);
  EXPECT_LT(dx, 1e-6 * dims[0] * cube);
  EXPECT_LT(dn, 1e-4);
}

TEST(GpuSurface, AnisotropicSurfaceAgreesWithCpu) {
  // Anisotropic mode (Yu & Turk) on a jittered ball, CPU vs CUDA: the field to float rounding
  // (the eigen solver and square roots run in float on both; fast math on the GPU), the mesh's
  // triangle count within 0.5% and its volume within 1e-3.
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const float s = 1e-3f;
  std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.012f, s);
  uint32_t h = 12345;
  for (Vec3& p : pts)
    for (float* c : {&p.x, &p.y, &p.z}) {
      h = h * 1664525u + 1013904223u;
      *c += 0.25f * s * (float(h >> 8) / 16777216.0f * 2 - 1);
    }
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  const Vec3 lo{-0.016f, -0.016f, -0.016f};
  const int dims[3] = {65, 65, 65};
  SurfaceMesh mesh[2];
  std::vector<float> field[2];
  for (int k = 0; k < 2; ++k) {
    const Backend b = k ? Backend::Cuda : Backend::Cpu;
    SortedCloud cloud(b, pts, K.H);
    Buffer<float> rho(b, cloud.n);
    rho.from_host(b, std::vector<float>(cloud.n, 1000.0f));
    field[k] = anisotropic_colour_field(cloud.ex, cloud.view(), cloud.x.data(), rho.data(), cloud.n,
                                        1000 * s * s * s, K, 0.9f, lo, 0.5f * s, dims);
    SurfaceOptions o;
    o.mode = SurfaceMode::Anisotropic;
    o.cube = 0.5f * s;
    o.iso = default_surface_iso(o.mode);
    mesh[k] = reconstruct_surface(cloud.ex, cloud.view(), cloud.x.data(), rho.data(), cloud.n,
                                  1000 * s * s * s, K, o);
  }
  double dmax = 0, fmax = 0;
  for (size_t i = 0; i < field[0].size(); ++i) {
    dmax = std::max<double>(dmax, std::abs(field[0][i] - field[1][i]));
    fmax = std::max<double>(fmax, field[0][i]);
  }
  std::printf(
      "anisotropic field cpu vs cuda: max diff %.3e of max %.3f; triangles %zu / %zu, "
      "volume %.6e / %.6e\n",
      dmax, fmax, mesh[0].triangles(), mesh[1].triangles(), mesh[0].volume(), mesh[1].volume());
  EXPECT_LT(dmax, 1e-4 * fmax);
  EXPECT_NEAR(double(mesh[1].triangles()), double(mesh[0].triangles()), 5e-3 * mesh[0].triangles());
  EXPECT_NEAR(mesh[1].volume(), mesh[0].volume(), 1e-3 * mesh[0].volume());
}
