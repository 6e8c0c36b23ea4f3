// Free-surface reconstruction for output (DIR/surface.pvd): the SPH colour field
// c(x) = sum_j (m / rho_j) W(|x - x_j|) on a regular grid, and its iso-surface c = iso.
// The isotropic mode of issue 5 (Yu & Turk's anisotropic kernels come next).
#pragma once
#include <cstdint>
#include <vector>

#include "io/point_data.h"
#include "kernels/exec.h"
#include "kernels/grid.h"
#include "kernels/sph_kernel.h"

namespace ferro {

struct SurfaceMesh {
  std::vector<Vec3> vertex, normal;  // m; unit outward normals
  std::vector<int32_t> tri;          // three vertex indices per triangle, outward (CCW) order
  size_t triangles() const { return tri.size() / 3; }
  double area() const;    // m^2
  double volume() const;  // m^3, by the divergence theorem (closed mesh)
};

// The colour field of the sorted particles of g (densities rho, mass m) on the grid of
// nodes lo + (i, j, k) cube, dims[0] x dims[1] x dims[2] (x fastest), on the backend.
std::vector<float> colour_field(const Exec& ex, const GridView& g, const float* rho, float mass,
                                const SphKernel& K, Vec3 lo, float cube, const int dims[3]);

// Iso-surface of a node field by marching tetrahedra: each cube is cut into six tetrahedra
// around its main diagonal, so neighbouring cubes split their shared faces the same way and
// the mesh is closed and manifold wherever the field is below iso on the grid's border.
SurfaceMesh extract_isosurface(const std::vector<float>& f, Vec3 lo, float cube, const int dims[3],
                               float iso);

// Both steps: a grid of cube-sized cells over the particles' bounds grown by the support.
SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, float cube, float iso);

// Triangles with a "normal" point array, for write_points(..., "vtp").
PointCloud surface_cloud(const SurfaceMesh& m);

}  // namespace ferro
