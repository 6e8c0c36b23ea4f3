// Error metrics of `ferro bench accuracy` (engine/cli/bench_accuracy.cpp): each compares one run's
// state with the reference run's, host-side, in double precision. SI units (m, A/m, kg/m^3).
// Definitions and their reasons: docs/accuracy.md.
#pragma once
#include <vector>

#include "engine/surface.h"
#include "kernels/vec.h"

namespace ferro {

// Closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_point_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c);

// Distance from each vertex of `from` to the surface of `to` (point to triangle, m), through a
// uniform grid of triangle bins searched ring by ring. Empty `to`: every distance is +inf.
std::vector<double> vertex_distances(const SurfaceMesh& from, const SurfaceMesh& to);

struct MeshDistance {
  double hausdorff = 0;  // m: max over both directions of the vertex-to-surface distance
  double mean = 0;       // m: vertex-area-weighted mean over both directions
};
// Symmetric distance between two meshes, sampled at their vertices (the meshes are fine
// compared with the differences measured: vertices lie within a grid cube of each other).
// NaN if either mesh is empty.
MeshDistance mesh_distance(const SurfaceMesh& a, const SurfaceMesh& b);

struct FieldError {
  double rel_rms = 0;  // sqrt(sum |H - Href|^2 / sum |Href|^2)
  double rel_max = 0;  // max |H - Href| / rms |Href|
};
// H and Href by particle id (same size).
FieldError field_error(const std::vector<Vec3>& H, const std::vector<Vec3>& Href);

struct DensityError {
  double mean = 0, max = 0;  // of |rho / rho0 - 1|
  // Of max(rho / rho0 - 1, 0): the solver's compression alone. Summation density is short at a
  // free surface whatever the solver, so |rho / rho0 - 1| there measures the surface fraction.
  double compression_mean = 0, compression_max = 0;
};
DensityError density_error(const std::vector<float>& rho, double rho0);
// RMS of (rho - rho_ref) / rho0 by particle id.
double density_difference(const std::vector<float>& rho, const std::vector<float>& rho_ref,
                          double rho0);

struct SurfaceHeights {
  double mean = 0;  // m: mean over occupied xy columns of the column's highest particle
  double peak = 0;  // m: the highest particle
};
// Columns of edge `column` (m) on the xy plane; the highest particle of a column is the free
// surface there (the fluid is a layer or a heap, not an overhang, in the cases this serves).
SurfaceHeights surface_heights(const std::vector<Vec3>& x, double column);

// Mean over the points a of the distance to the nearest point of b (m); NaN if either is empty.
double mean_nearest_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

}  // namespace ferro
