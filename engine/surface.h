// Free-surface reconstruction for output (DIR/surface.pvd): a colour field on a regular grid of
// nodes and its iso-surface, both on the backend (CPU or CUDA, one source).
//  - isotropic: c(x) = sum_j (m / rho_j) W(|x - x_j|), the run's SPH kernel;
//  - anisotropic (Yu & Turk 2010): c(x) = sum_j (m / rho_j) det(G_j) W(|G_j (x - xbar_j)|) with
//    Laplacian-smoothed centres xbar_j and ellipsoids G_j from the neighbourhood's covariance
//    (kernels/anisotropy.h).
// The iso-surface: marching tetrahedra (kernels/surface_mt.h), closed and manifold, vertices
// one per crossing grid edge, the same mesh in the same order on both backends.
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

enum class SurfaceMode { Isotropic, Anisotropic };

// The default level of each mode's colour field. Anisotropic: calibrated so that a jittered
// (disordered) slab keeps its volume (docs/physics.md, Surface; tests/test_surface.cpp).
float default_surface_iso(SurfaceMode mode);

struct SurfaceOptions {
  SurfaceMode mode = SurfaceMode::Isotropic;
  float cube = 0;          // grid node spacing, m
  float iso = 0.5f;        // level of the colour field
  float smoothing = 0.9f;  // anisotropic: Laplacian smoothing lambda of the kernel centres
  bool operator==(const SurfaceOptions& o) const {
    return mode == o.mode && cube == o.cube && iso == o.iso && smoothing == o.smoothing;
  }
};

// The colour field of the sorted particles of g (densities rho, mass m) on the grid of
// nodes lo + (i, j, k) cube, dims[0] x dims[1] x dims[2] (x fastest), on the backend; copied
// to the host.
std::vector<float> colour_field(const Exec& ex, const GridView& g, const float* rho, float mass,
                                const SphKernel& K, Vec3 lo, float cube, const int dims[3]);
// The anisotropic colour field of the n sorted particles x of g, on the same kind of grid.
std::vector<float> anisotropic_colour_field(const Exec& ex, const GridView& g, const Vec3* x,
                                            const float* rho, int n, float mass, const SphKernel& K,
                                            float smoothing, Vec3 lo, float cube,
                                            const int dims[3]);

// Iso-surface of a node field (inside: f > iso) by marching tetrahedra: each cube is cut into
// six tetrahedra around its main diagonal, so neighbouring cubes split their shared faces the
// same way and the mesh is closed and manifold wherever the field is below iso on the grid's
// border. Normals: minus the field's gradient (central differences), interpolated.
// This one runs on the CPU backend from a host field.
SurfaceMesh extract_isosurface(const std::vector<float>& f, Vec3 lo, float cube, const int dims[3],
                               float iso);
// The same on a backend, from a field in that backend's memory (f_dev); only the mesh comes
// back to the host. offset (m) moves every vertex along its outward normal (the anisotropic
// mode's compensation of its centre smoothing).
SurfaceMesh extract_isosurface(const Exec& ex, const float* f_dev, Vec3 lo, float cube,
                               const int dims[3], float iso, float offset = 0);

// Field and extraction: a grid of cube-sized cells over the particles' bounds grown by the
// support plus one cube, on the backend.
SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, const SurfaceOptions& o);
// Isotropic mode.
SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, float cube, float iso);

// Triangles with a "normal" point array, for write_points(..., "vtp").
PointCloud surface_cloud(const SurfaceMesh& m);

}  // namespace ferro
