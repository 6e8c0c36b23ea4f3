#include "engine/accuracy_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

namespace ferro {

namespace {
using D3 = std::array<double, 3>;
D3 d3(Vec3 v) { return {v.x, v.y, v.z}; }
D3 sub(const D3& a, const D3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
D3 add_scaled(const D3& a, double s, const D3& b) {
  return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]};
}
double dotd(const D3& a, const D3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double dist2(const D3& a, const D3& b) { return dotd(sub(a, b), sub(a, b)); }
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Ericson 5.1.5 in double precision: the Voronoi region of p decides vertex, edge or face.
D3 closest_on_triangle(const D3& p, const D3& a, const D3& b, const D3& c) {
  const D3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dotd(ab, ap), d2 = dotd(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const D3 bp = sub(p, b);
  const double d3v = dotd(ab, bp), d4 = dotd(ac, bp);
  if (d3v >= 0 && d4 <= d3v) return b;
  const double vc = d1 * d4 - d3v * d2;
  if (vc <= 0 && d1 >= 0 && d3v <= 0) return add_scaled(a, d1 / (d1 - d3v), ab);
  const D3 cp = sub(p, c);
  const double d5 = dotd(ab, cp), d6 = dotd(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return add_scaled(a, d2 / (d2 - d6), ac);
  const double va = d3v * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3v) >= 0 && (d5 - d6) >= 0)
    return add_scaled(b, (d4 - d3v) / ((d4 - d3v) + (d5 - d6)), sub(c, b));
  const double den = 1 / (va + vb + vc);
  return add_scaled(add_scaled(a, vb * den, ab), vc * den, ac);
}

// Triangles binned by their bounding boxes into cubic cells over a box that holds the
// queries too, so a query's cell index is exact and the ring bound below holds.
struct TriangleGrid {
  D3 lo{};
  double h = 1;
  int dims[3] = {1, 1, 1};
  std::vector<int> start, tris;  // CSR: cell -> triangle indices

  int cell_coord(double v, int a) const {
    return std::clamp(int(std::floor((v - lo[a]) / h)), 0, dims[a] - 1);
  }
  size_t cell(int i, int j, int k) const { return (size_t(k) * dims[1] + j) * dims[0] + i; }
};

TriangleGrid build_grid(const SurfaceMesh& m, const std::vector<Vec3>& queries) {
  TriangleGrid g;
  D3 lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  auto grow = [&](const Vec3& v) {
    const D3 p = d3(v);
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  };
  for (const Vec3& v : m.vertex) grow(v);
  for (const Vec3& v : queries) grow(v);
  // Cells about two mean edges wide (a few triangles each), at most 256 per axis.
  double edge = 0;
  const size_t nt = m.triangles();
  for (size_t t = 0; t < nt; ++t)
    edge += std::sqrt(dist2(d3(m.vertex[m.tri[3 * t]]), d3(m.vertex[m.tri[3 * t + 1]])));
  edge = nt ? edge / nt : 1;
  double extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, hi[a] - lo[a]);
  g.h = std::max({2 * edge, extent / 256, 1e-12});
  g.lo = lo;
  for (int a = 0; a < 3; ++a) g.dims[a] = std::max(1, int(std::ceil((hi[a] - lo[a]) / g.h)) + 1);
  const size_t cells = size_t(g.dims[0]) * g.dims[1] * g.dims[2];
  std::vector<std::vector<int>> bins(cells);
  for (size_t t = 0; t < nt; ++t) {
    int c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      double mn = kInf, mx = -kInf;
      for (int k = 0; k < 3; ++k) {
        const double v = d3(m.vertex[m.tri[3 * t + k]])[a];
        mn = std::min(mn, v), mx = std::max(mx, v);
      }
      c0[a] = g.cell_coord(mn, a), c1[a] = g.cell_coord(mx, a);
    }
    for (int k = c0[2]; k <= c1[2]; ++k)
      for (int j = c0[1]; j <= c1[1]; ++j)
        for (int i = c0[0]; i <= c1[0]; ++i) bins[g.cell(i, j, k)].push_back(int(t));
  }
  g.start.assign(cells + 1, 0);
  for (size_t c = 0; c < cells; ++c) g.start[c + 1] = g.start[c] + int(bins[c].size());
  g.tris.reserve(size_t(g.start[cells]));
  for (const auto& b : bins) g.tris.insert(g.tris.end(), b.begin(), b.end());
  return g;
}

// Per-vertex area: a third of each adjacent triangle's (the weights of the mean distance).
std::vector<double> vertex_areas(const SurfaceMesh& m) {
  std::vector<double> w(m.vertex.size(), 0);
  for (size_t t = 0; t < m.triangles(); ++t) {
    const D3 a = d3(m.vertex[m.tri[3 * t]]), b = d3(m.vertex[m.tri[3 * t + 1]]),
             c = d3(m.vertex[m.tri[3 * t + 2]]);
    const D3 u = sub(b, a), v = sub(c, a);
    const D3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double area = 0.5 * std::sqrt(dotd(n, n));
    for (int k = 0; k < 3; ++k) w[m.tri[3 * t + k]] += area / 3;
  }
  return w;
}
}  // namespace

Vec3 closest_point_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  const D3 q = closest_on_triangle(d3(p), d3(a), d3(b), d3(c));
  return {float(q[0]), float(q[1]), float(q[2])};
}

std::vector<double> vertex_distances(const SurfaceMesh& from, const SurfaceMesh& to) {
  std::vector<double> out(from.vertex.size(), kInf);
  if (to.triangles() == 0) return out;
  const TriangleGrid g = build_grid(to, from.vertex);
  const int rmax = std::max({g.dims[0], g.dims[1], g.dims[2]});
  for (size_t q = 0; q < from.vertex.size(); ++q) {
    const D3 p = d3(from.vertex[q]);
    const int ci = g.cell_coord(p[0], 0), cj = g.cell_coord(p[1], 1), ck = g.cell_coord(p[2], 2);
    double best2 = kInf;
    // Ring r: the cells at Chebyshev distance r from p's cell. Every cell beyond ring r is at
    // least r h from p, so the search stops once the best distance is within that.
    for (int r = 0; r <= rmax; ++r) {
      auto visit = [&](int i, int j, int k) {
        const size_t c = g.cell(i, j, k);
        for (int s = g.start[c]; s < g.start[c + 1]; ++s) {
          const int t = g.tris[size_t(s)];
          const D3 x =
              closest_on_triangle(p, d3(to.vertex[to.tri[3 * t]]), d3(to.vertex[to.tri[3 * t + 1]]),
                                  d3(to.vertex[to.tri[3 * t + 2]]));
          best2 = std::min(best2, dist2(p, x));
        }
      };
      const int i0 = std::max(0, ci - r), i1 = std::min(g.dims[0] - 1, ci + r);
      for (int k = std::max(0, ck - r); k <= std::min(g.dims[2] - 1, ck + r); ++k)
        for (int j = std::max(0, cj - r); j <= std::min(g.dims[1] - 1, cj + r); ++j) {
          if (std::abs(k - ck) == r || std::abs(j - cj) == r) {
            for (int i = i0; i <= i1; ++i) visit(i, j, k);  // a face of the shell: whole row
          } else {
            if (ci - r >= 0) visit(ci - r, j, k);  // inside: the row's two ends only
            if (r > 0 && ci + r < g.dims[0]) visit(ci + r, j, k);
          }
        }
      if (best2 <= double(r) * g.h * double(r) * g.h) break;
    }
    out[q] = std::sqrt(best2);
  }
  return out;
}

MeshDistance mesh_distance(const SurfaceMesh& a, const SurfaceMesh& b) {
  if (a.triangles() == 0 || b.triangles() == 0) return {kNaN, kNaN};
  MeshDistance r;
  double sum = 0, wsum = 0;
  for (int side = 0; side < 2; ++side) {
    const SurfaceMesh& from = side ? b : a;
    const std::vector<double> d = vertex_distances(from, side ? a : b);
    const std::vector<double> w = vertex_areas(from);
    for (size_t i = 0; i < d.size(); ++i) {
      r.hausdorff = std::max(r.hausdorff, d[i]);
      sum += w[i] * d[i];
      wsum += w[i];
    }
  }
  r.mean = wsum > 0 ? sum / wsum : kNaN;
  return r;
}

FieldError field_error(const std::vector<Vec3>& H, const std::vector<Vec3>& Href) {
  if (H.size() != Href.size() || H.empty()) return {kNaN, kNaN};
  double num = 0, den = 0, mx = 0;
  for (size_t i = 0; i < H.size(); ++i) {
    const double e2 = dist2(d3(H[i]), d3(Href[i]));
    num += e2;
    den += dotd(d3(Href[i]), d3(Href[i]));
    mx = std::max(mx, e2);
  }
  if (!(den > 0)) return {kNaN, kNaN};
  return {std::sqrt(num / den), std::sqrt(mx / (den / double(H.size())))};
}

DensityError density_error(const std::vector<float>& rho, double rho0) {
  if (rho.empty()) return {kNaN, kNaN, kNaN, kNaN};
  DensityError e;
  for (float r : rho) {
    const double d = r / rho0 - 1, c = std::max(d, 0.0);
    e.mean += std::fabs(d);
    e.max = std::max(e.max, std::fabs(d));
    e.compression_mean += c;
    e.compression_max = std::max(e.compression_max, c);
  }
  e.mean /= double(rho.size());
  e.compression_mean /= double(rho.size());
  return e;
}

double density_difference(const std::vector<float>& rho, const std::vector<float>& rho_ref,
                          double rho0) {
  if (rho.size() != rho_ref.size() || rho.empty()) return kNaN;
  double s = 0;
  for (size_t i = 0; i < rho.size(); ++i) {
    const double d = (double(rho[i]) - rho_ref[i]) / rho0;
    s += d * d;
  }
  return std::sqrt(s / double(rho.size()));
}

SurfaceHeights surface_heights(const std::vector<Vec3>& x, double column) {
  if (x.empty() || !(column > 0)) return {kNaN, kNaN};
  double x0 = kInf, y0 = kInf;
  for (const Vec3& p : x) x0 = std::min(x0, double(p.x)), y0 = std::min(y0, double(p.y));
  std::map<std::pair<long, long>, double> top;
  SurfaceHeights s{0, -kInf};
  for (const Vec3& p : x) {
    const std::pair<long, long> key{long(std::floor((p.x - x0) / column)),
                                    long(std::floor((p.y - y0) / column))};
    auto it = top.find(key);
    if (it == top.end())
      top.emplace(key, double(p.z));
    else
      it->second = std::max(it->second, double(p.z));
    s.peak = std::max(s.peak, double(p.z));
  }
  for (const auto& kv : top) s.mean += kv.second;
  s.mean /= double(top.size());
  return s;
}

double mean_nearest_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.empty() || b.empty()) return kNaN;
  double sum = 0;
  for (const Vec3& p : a) {
    double best = kInf;
    for (const Vec3& q : b) best = std::min(best, dist2(d3(p), d3(q)));
    sum += std::sqrt(best);
  }
  return sum / double(a.size());
}

}  // namespace ferro
