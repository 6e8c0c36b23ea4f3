// Surface reconstruction (isotropic colour field + marching tetrahedra): closed, manifold,
// outward, and the right size for a sphere of particles.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "engine/surface.h"
#include "tests/mag_helpers.h"
#include "tests/mesh_checks.h"

using namespace ferro;

namespace {
constexpr double kPi = 3.14159265358979;
}  // namespace

TEST(Surface, SphereOfParticlesGivesAClosedSphere) {
  // Reference: a sphere of radius R (area 4 pi R^2, volume 4/3 pi R^3). The colour field's
  // 0.5 level lies near the lattice's outer boundary, which is within s/2 of R.
  const float s = 1e-3f, R = 0.01f;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, R, s);
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  SortedCloud cloud(Backend::Cpu, pts, K.H);
  const float rho0 = 1000, mass = rho0 * s * s * s;
  Buffer<float> rho(Backend::Cpu, cloud.n);
  std::vector<float> r(cloud.n, rho0);
  rho.from_host(Backend::Cpu, r);
  for (float cube_in_s : {1.0f, 0.5f}) {
    const SurfaceMesh m = reconstruct_surface(cloud.ex, cloud.view(), cloud.x.data(), rho.data(),
                                              cloud.n, mass, K, cube_in_s * s, 0.5f);
    ASSERT_GT(m.triangles(), 100u);
    expect_closed_oriented(m);
    const double Va = 4.0 / 3.0 * kPi * R * R * R, Aa = 4 * kPi * R * R;
    std::printf("cube %.2f s: %zu triangles, volume %.4f of 4/3 pi R^3, area %.4f of 4 pi R^2\n",
                cube_in_s, m.triangles(), m.volume() / Va, m.area() / Aa);
    EXPECT_GT(m.volume(), 0);  // outward orientation
    EXPECT_NEAR(m.volume() / Va, 1.0, 0.06);
    EXPECT_NEAR(m.area() / Aa, 1.0, 0.06);
    // Vertex normals point outward (radially, for a sphere).
    int inward = 0;
    for (size_t i = 0; i < m.vertex.size(); ++i) inward += dot(m.normal[i], m.vertex[i]) < 0;
    EXPECT_EQ(inward, 0);
  }
}

TEST(Surface, TwoSeparateDropsGiveTwoComponents) {
  // Marching tetrahedra on a field of two blobs: both closed, volumes add up.
  const float s = 1e-3f;
  std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.004f, s);
  const std::vector<Vec3> b = sphere_lattice({0.02f, 0, 0}, 0.004f, s);
  pts.insert(pts.end(), b.begin(), b.end());
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  SortedCloud cloud(Backend::Cpu, pts, K.H);
  Buffer<float> rho(Backend::Cpu, cloud.n);
  rho.from_host(Backend::Cpu, std::vector<float>(cloud.n, 1000.0f));
  const SurfaceMesh m = reconstruct_surface(cloud.ex, cloud.view(), cloud.x.data(), rho.data(),
                                            cloud.n, 1000 * s * s * s, K, 0.5f * s, 0.5f);
  expect_closed_oriented(m);
  EXPECT_NEAR(m.volume() / (2 * 4.0 / 3.0 * kPi * 0.004 * 0.004 * 0.004), 1.0, 0.12);
}
