// Geometry of a case in double precision: magnet bodies (distances, box overlap), a bar's local
// axes, and the particle count estimate (lattice points of the blocks and the walls).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "io/case_internal.h"

// Eigen here gives the same numbers, bit for bit, as the std::array helpers it replaced (dot3,
// sub3, cross3, norm3, normalize3), so every overlap decision stays the same: cross() and the
// element-wise +, -, / do the same operation on each component, and a 3-vector's dot() (and the
// squaredNorm() under norm()) sums as (x0 + x1) + x2, the order of a0*b0 + a1*b1 + a2*b2, because
// Eigen takes the first two products as one 2-wide SIMD packet of doubles. Unvectorized Eigen
// sums x0 + (x1 + x2) instead, hence the check. The build passes no -march, so there is no FMA
// and neither form is contracted.
#ifndef EIGEN_VECTORIZE
#error "io/case_geometry.cpp needs Eigen's vectorized 3-vector sums (see the comment above)"
#endif

namespace ferro {
namespace case_detail {

// ---- Geometry of magnet bodies (double precision) ----

// v / |v|, scaled first so that tiny or huge components neither underflow nor overflow.
// False (v unchanged) for the zero vector.
bool normalize_scaled(Vec3& v) {
  const double s = std::max({std::fabs(v[0]), std::fabs(v[1]), std::fabs(v[2])});
  if (!(s > 0)) return false;
  const Vec3 u = v / s;
  v = u / u.norm();
  return true;
}

bool normalize_scaled(Vec3d& v) {
  Vec3 e = to_eigen(v);
  if (!normalize_scaled(e)) return false;
  v = to_array(e);
  return true;
}

// Squared distance from point p to an oriented box (0 inside).
double obb_distance2(const OrientedBox& b, const Vec3& p) {
  const Vec3 r = p - b.center;
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double q = std::fabs(r.dot(b.axes[k])) - b.half[k];
    if (q > 0) d2 += q * q;
  }
  return d2;
}

// Squared distance from point p to the axis-aligned box [mn, mx] (0 inside).
double aabb_distance2(const Vec3& mn, const Vec3& mx, const Vec3& p) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double q = p[a] < mn[a] ? mn[a] - p[a] : (p[a] > mx[a] ? p[a] - mx[a] : 0);
    d2 += q * q;
  }
  return d2;
}

// Whether the axis-aligned box [mn, mx] and the oriented box b share interior points:
// the separating-axis test over the 15 candidate axes (3 world axes, 3 box axes, their 9 cross
// products; a cross product of (nearly) parallel edges is skipped: the face axes decide then).
// Boxes that only touch are not overlapping.
bool aabb_obb_overlap(const Vec3& mn, const Vec3& mx, const OrientedBox& b) {
  const Vec3 ca = (mn + mx) / 2.0;
  const Vec3 ha = (mx - mn) / 2.0;
  const Vec3 t = b.center - ca;
  auto separated = [&](Vec3 l) {
    if (!normalize_scaled(l)) return false;  // degenerate axis: no information
    double ra = 0, rb = 0;
    for (int k = 0; k < 3; ++k) {
      ra += ha[k] * std::fabs(l[k]);
      rb += b.half[k] * std::fabs(l.dot(b.axes[k]));
    }
    return std::fabs(t.dot(l)) >= ra + rb;
  };
  const Vec3 world[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int i = 0; i < 3; ++i)
    if (separated(world[i]) || separated(b.axes[i])) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3 l = world[i].cross(b.axes[j]);
      if (l.norm() < 1e-9) continue;  // parallel edges
      if (separated(l)) return false;
    }
  return true;
}

}  // namespace case_detail

using case_detail::normalize_scaled;
using case_detail::to_array;
using case_detail::to_eigen;
using case_detail::Vec3;

// The local axes {ex, ey, ez} of a bar magnet whose local z is `axis` (any nonzero vector; it is
// normalised), declared in io/case.h for the engine, which needs the same rule (cases/README.md,
// "Bar magnet axes"): ez = axis / |axis|; ex = normalize(world_y x ez), unless ez is parallel to
// world y (|world_y x ez| < 1e-6), then ex = normalize(ez x world_x); ey = ez x ex. For
// axis = +z this gives ex = +x, ey = +y.
std::array<Vec3d, 3> bar_local_axes(const Vec3d& axis) {
  Vec3 ez = to_eigen(axis);
  if (!normalize_scaled(ez)) ez = Vec3::UnitZ();
  Vec3 ex = Vec3::UnitY().cross(ez);                   // world_y x ez
  if (ex.norm() < 1e-6) ex = ez.cross(Vec3::UnitX());  // ez parallel to world y
  normalize_scaled(ex);
  return {to_array(ex), to_array(ez.cross(ex)), to_array(ez)};
}

// ---- Particle count ----

namespace {

// The domain's lattice (walls): n = floor(length / spacing + 1/2) cells per axis.
double lattice_count(double length, double spacing) {
  if (!(length > 0) || !(spacing > 0)) return 0;
  return std::floor(length / spacing + 0.5);
}

double sphere_count(const FluidBlock& b, double s) {
  const double r = b.radius;
  const double n = block_lattice_points(2 * r, s, false);
  if (n <= 0) return 0;
  if (n * n > 4e6)
    return 4.0 / 3.0 * 3.14159265358979323846 * r * r * r / (s * s * s);  // far above any limit
  const long long m = static_cast<long long>(n);
  auto coord = [&](int axis, long long i) { return (b.center[axis] - r) + (i + 0.5) * s; };
  double count = 0;
  for (long long i = 0; i < m; ++i) {
    const double dx = coord(0, i) - b.center[0];
    for (long long j = 0; j < m; ++j) {
      const double dy = coord(1, j) - b.center[1];
      const double h2 = r * r - dx * dx - dy * dy;
      if (h2 < 0) continue;
      auto inside = [&](long long k) {
        const double dz = coord(2, k) - b.center[2];
        return dx * dx + dy * dy + dz * dz <= r * r;
      };
      // Analytic range of k, then nudged so the predicate above decides the boundary points.
      const double h = std::sqrt(h2);
      long long k0 = std::max(0LL, static_cast<long long>(std::ceil((r - h) / s - 0.5)));
      long long k1 = std::min(m - 1, static_cast<long long>(std::floor((r + h) / s - 0.5)));
      while (k0 > 0 && inside(k0 - 1)) --k0;
      while (k0 <= k1 && !inside(k0)) ++k0;
      while (k1 < m - 1 && inside(k1 + 1)) ++k1;
      while (k1 >= k0 && !inside(k1)) --k1;
      if (k1 >= k0) count += static_cast<double>(k1 - k0 + 1);
    }
  }
  return count;
}

}  // namespace

// Lattice points of a fluid block along one axis, at lo + (i + 1/2) s, i = 0..n-1: a box side
// of length L holds n = floor(L/s) of them (a whole number of spacings within 1e-6), so none
// leaves the box; a sphere's bounding lattice has n = round(2r/s) (its points are then kept
// where |p - c| <= r).
double block_lattice_points(double length, double spacing, bool box) {
  if (!(length > 0) || !(spacing > 0)) return 0;
  return box ? std::floor(length / spacing + 1e-6) : std::floor(length / spacing + 0.5);
}

ParticleEstimate estimate_particles(const Case& c) {
  ParticleEstimate e;
  const double s = c.fluid.spacing;
  if (!(s > 0)) return e;
  for (const FluidBlock& b : c.fluid.blocks) {
    if (b.shape == FluidBlock::Shape::Box)
      e.fluid += block_lattice_points(b.max[0] - b.min[0], s, true) *
                 block_lattice_points(b.max[1] - b.min[1], s, true) *
                 block_lattice_points(b.max[2] - b.min[2], s, true);
    else
      e.fluid += sphere_count(b, s);
  }
  // Two wall layers at `s` around the domain: the lattice of the domain box grown by 2 s on
  // every side, less the domain's own lattice (at least one point per axis).
  double inner = 1, outer = 1;
  for (int a = 0; a < 3; ++a) {
    const double n = std::max(1.0, lattice_count(c.domain.max[a] - c.domain.min[a], s));
    inner *= n;
    outer *= n + 4;
  }
  e.boundary = outer - inner;
  return e;
}

}  // namespace ferro
