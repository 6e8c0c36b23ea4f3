// Point clouds sorted by cell for the magnetics tests (the solver needs the grid for its
// near-field correction), and lattice-sampled bodies.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/magnetics.h"
#include "engine/neighbor_search.h"

namespace ferro {

struct SortedCloud {
  Exec ex;
  SortedGrid grid;
  Buffer<Vec3> x;
  std::vector<uint32_t> perm;  // sorted slot -> input index
  int n = 0;
  SortedCloud(Backend b, const std::vector<Vec3>& pts, float H) {
    ex.backend = b;
    n = static_cast<int>(pts.size());
    Vec3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
    for (const Vec3& p : pts) {
      lo = {std::fmin(lo.x, p.x), std::fmin(lo.y, p.y), std::fmin(lo.z, p.z)};
      hi = {std::fmax(hi.x, p.x), std::fmax(hi.y, p.y), std::fmax(hi.z, p.z)};
    }
    const Vec3 pad{H, H, H};
    grid.params = make_grid(lo - pad, hi + pad, H, 1);
    Buffer<Vec3> raw;
    raw.from_host(b, pts);
    sort_by_cell(ex, grid, raw.data(), n);
    x.reset(b, n);
    gather(ex, grid.perm.data(), raw.data(), x.data(), n);
    perm = grid.perm.to_host();
  }
  GridView view() const { return grid.view(x.data()); }
  std::vector<Vec3> host_x() const { return x.to_host(); }
};

// Simple cubic lattice of spacing s (cell centres) inside a sphere.
inline std::vector<Vec3> sphere_lattice(Vec3 c, float R, float s) {
  std::vector<Vec3> out;
  const int m = static_cast<int>(std::ceil(R / s)) + 1;
  for (int k = -m; k < m; ++k)
    for (int j = -m; j < m; ++j)
      for (int i = -m; i < m; ++i) {
        const Vec3 d{(i + 0.5f) * s, (j + 0.5f) * s, (k + 0.5f) * s};
        if (norm(d) <= R) out.push_back(c + d);
      }
  return out;
}

inline MagneticsParams mag_params(float chi, float s, MagSolver solver, float tol = 1e-5f) {
  MagneticsParams P;
  P.law.chi = chi;
  P.solver = solver;
  P.tolerance = tol;
  P.max_iterations = 2000;
  P.volume = s * s * s;
  P.kernel = DipoleKernel::make(2.0f * s);
  return P;
}

// Largest |a_i - b_i| over the largest |a_i| (the CPU-vs-CUDA agreement measure).
inline double max_rel(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0, big = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    d = std::max<double>(d, norm(a[i] - b[i]));
    big = std::max<double>(big, norm(a[i]));
  }
  return d / big;
}

inline MagnetSet uniform_field(Vec3 h) {
  MagnetSet m;
  m.n = 1;
  m.m[0].kind = MagnetKind::Uniform;
  m.m[0].uniform = h;
  return m;
}

inline MagnetSet one_dipole(Vec3 p, Vec3 moment, float radius = 0) {
  MagnetSet m;
  m.n = 1;
  m.m[0].kind = MagnetKind::Dipole;
  m.m[0].dipole.position = p;
  m.m[0].dipole.moment = moment;
  m.m[0].dipole.radius = radius;
  return m;
}

}  // namespace ferro
