// Our iso-extraction against VTK's: vtkFlyingEdges3D (VTK 9, a marching-cubes variant) on the
// same scalar grid is the reference. The grids: the isotropic colour field of a ball of
// particles and of a jittered slab. Area and volume (divergence theorem over both meshes'
// triangles) must agree within 1%. Built only with VTK (FERRO_VTK).
#include <gtest/gtest.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "engine/surface.h"
#include "tests/mag_helpers.h"

using namespace ferro;

namespace {
struct AreaVolume {
  double area = 0, volume = 0;
  size_t triangles = 0;
};

AreaVolume vtk_flying_edges(const std::vector<float>& f, Vec3 lo, float cube, const int dims[3],
                            float iso) {
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(dims[0], dims[1], dims[2]);
  img->SetOrigin(lo.x, lo.y, lo.z);
  img->SetSpacing(cube, cube, cube);
  auto a = vtkSmartPointer<vtkFloatArray>::New();
  a->SetName("c");
  a->SetNumberOfTuples(vtkIdType(f.size()));
  for (size_t i = 0; i < f.size(); ++i) a->SetValue(vtkIdType(i), f[i]);  // x fastest, as ours
  img->GetPointData()->SetScalars(a);
  auto fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
  fe->SetInputData(img);
  fe->SetValue(0, iso);
  fe->ComputeNormalsOff();
  fe->Update();
  vtkPolyData* pd = fe->GetOutput();
  AreaVolume r;
  vtkCellArray* polys = pd->GetPolys();
  vtkIdType npts;
  const vtkIdType* ids;
  double p[3][3];
  for (polys->InitTraversal(); polys->GetNextCell(npts, ids);) {
    if (npts != 3) continue;
    for (int k = 0; k < 3; ++k) pd->GetPoint(ids[k], p[k]);
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double v[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    r.area += 0.5 * std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    const double q[3] = {p[1][1] * p[2][2] - p[1][2] * p[2][1],
                         p[1][2] * p[2][0] - p[1][0] * p[2][2],
                         p[1][0] * p[2][1] - p[1][1] * p[2][0]};
    r.volume += (p[0][0] * q[0] + p[0][1] * q[1] + p[0][2] * q[2]) / 6.0;
    ++r.triangles;
  }
  return r;
}

void compare(const char* what, const std::vector<Vec3>& pts, float s, float cube, float iso) {
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  SortedCloud cloud(Backend::Cpu, pts, K.H);
  Buffer<float> rho(Backend::Cpu, cloud.n);
  rho.from_host(Backend::Cpu, std::vector<float>(cloud.n, 1000.0f));
  Vec3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  for (const Vec3& p : pts) {
    lo = {std::fmin(lo.x, p.x), std::fmin(lo.y, p.y), std::fmin(lo.z, p.z)};
    hi = {std::fmax(hi.x, p.x), std::fmax(hi.y, p.y), std::fmax(hi.z, p.z)};
  }
  const float pad = K.H + cube;
  lo = lo - Vec3{pad, pad, pad};
  hi = hi + Vec3{pad, pad, pad};
  const int dims[3] = {int(std::ceil((hi.x - lo.x) / cube)) + 1,
                       int(std::ceil((hi.y - lo.y) / cube)) + 1,
                       int(std::ceil((hi.z - lo.z) / cube)) + 1};
  const std::vector<float> f =
      colour_field(cloud.ex, cloud.view(), rho.data(), 1000 * s * s * s, K, lo, cube, dims);
  const SurfaceMesh m = extract_isosurface(f, lo, cube, dims, iso);
  const AreaVolume v = vtk_flying_edges(f, lo, cube, dims, iso);
  std::printf(
      "%s: ours %zu triangles, area %.6e m^2, volume %.6e m^3; vtkFlyingEdges3D %zu "
      "triangles, area %.6e, volume %.6e; ratio area %.5f, volume %.5f\n",
      what, m.triangles(), m.area(), m.volume(), v.triangles, v.area, v.volume, m.area() / v.area,
      m.volume() / v.volume);
  ASSERT_GT(v.triangles, 100u);
  // VTK's winding may be either way; compare magnitudes.
  EXPECT_NEAR(m.area() / v.area, 1.0, 0.01);
  EXPECT_NEAR(m.volume() / std::fabs(v.volume), 1.0, 0.01);
}
}  // namespace

TEST(SurfaceVtk, BallColourFieldMatchesFlyingEdges) {
  const float s = 1e-3f;
  compare("ball R = 10 s, cube 0.5 s", sphere_lattice({0, 0, 0}, 0.01f, s), s, 0.5f * s, 0.5f);
}

TEST(SurfaceVtk, JitteredSlabColourFieldMatchesFlyingEdges) {
  const float s = 1e-3f;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  std::vector<Vec3> pts;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 30; ++i)
        pts.push_back({(i + 0.5f + u(rng)) * s, (j + 0.5f + u(rng)) * s, (k + 0.5f + u(rng)) * s});
  compare("jittered slab 30 x 30 x 10 s, cube 0.5 s", pts, s, 0.5f * s, 0.5f);
}
