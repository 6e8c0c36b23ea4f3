#include "engine/scene.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace ferro {

namespace {
struct HashGrid {
  double cell;
  std::unordered_map<int64_t, std::vector<int>> cells;
  static int64_t key(int64_t i, int64_t j, int64_t k) {
    return (i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42);
  }
  int64_t c(double v) const { return static_cast<int64_t>(std::floor(v / cell)); }
  bool near(const std::vector<Vec3>& pts, double x, double y, double z, double r) const {
    const int64_t ci = c(x), cj = c(y), ck = c(z);
    for (int64_t k = ck - 1; k <= ck + 1; ++k)
      for (int64_t j = cj - 1; j <= cj + 1; ++j)
        for (int64_t i = ci - 1; i <= ci + 1; ++i) {
          auto it = cells.find(key(i, j, k));
          if (it == cells.end()) continue;
          for (int n : it->second) {
            const double dx = pts[n].x - x, dy = pts[n].y - y, dz = pts[n].z - z;
            if (dx * dx + dy * dy + dz * dz < r * r) return true;
          }
        }
    return false;
  }
  void add(int n, double x, double y, double z) { cells[key(c(x), c(y), c(z))].push_back(n); }
};
}  // namespace

FluidSample sample_fluid(const Case& c) {
  FluidSample out;
  const double s = c.fluid.spacing;
  HashGrid hash{s, {}};
  // No particle closer than half a spacing to a wall (the walls' first layer then sits a whole
  // spacing away, as inside the lattice); the small tolerance keeps the points of a block that
  // starts at a wall.
  const double margin = 0.5 * s * (1 - 1e-6);
  auto emit = [&](double x, double y, double z, const Vec3d& vel) {
    const double p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a)
      if (p[a] < c.domain.min[a] + margin || p[a] > c.domain.max[a] - margin) return;
    if (hash.near(out.x, x, y, z, 0.5 * s)) return;
    hash.add(static_cast<int>(out.x.size()), x, y, z);
    out.x.push_back(make_vec3(float(x), float(y), float(z)));
    out.v.push_back(to_vec3(vel));
  };
  // The lattice rule of estimate_particles() (io/case_geometry.cpp, block_lattice_points): a box
  // gets n = floor(L/s) points per axis (a whole number of spacings within 1e-6) at
  // lo + (i + 1/2) s, so no particle leaves its block and the block is never over-filled (n =
  // round(L/s) put 14 layers of 7.3 mm into 0.1 m, the last 1.4 mm from the wall: issue 16); a
  // sphere keeps the points of its bounding box's lattice, n = round(2r/s), with |p - c| <= r.
  auto count = [&](double len, bool box) { return int(block_lattice_points(len, s, box)); };
  for (const FluidBlock& b : c.fluid.blocks) {
    const bool box = b.shape == FluidBlock::Shape::Box;
    Vec3d lo = b.min;
    int n[3];
    for (int a = 0; a < 3; ++a) {
      if (!box) lo[a] = b.center[a] - b.radius;
      n[a] = count(box ? b.max[a] - b.min[a] : 2 * b.radius, box);
    }
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const double x = lo[0] + (i + 0.5) * s, y = lo[1] + (j + 0.5) * s,
                       z = lo[2] + (k + 0.5) * s;
          if (!box) {
            const double dx = x - b.center[0], dy = y - b.center[1], dz = z - b.center[2];
            if (dx * dx + dy * dy + dz * dz > b.radius * b.radius) continue;
          }
          emit(x, y, z, b.velocity);
        }
  }
  return out;
}

WallSample sample_walls(const Case& c, int layers) {
  const double s = c.fluid.spacing;
  std::vector<double> coords[3], width[3];
  std::vector<char> outside[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = c.domain.min[a], hi = c.domain.max[a];
    const int n = std::max(1, static_cast<int>(std::lround((hi - lo) / s)));
    const double sa = (hi - lo) / n;
    for (int i = 0; i < n; ++i) {
      coords[a].push_back(lo + (i + 0.5) * sa);
      width[a].push_back(sa);
      outside[a].push_back(0);
    }
    for (int k = 0; k < layers; ++k) {
      coords[a].push_back(lo - (k + 0.5) * s);
      coords[a].push_back(hi + (k + 0.5) * s);
      for (int t = 0; t < 2; ++t) {
        width[a].push_back(s);
        outside[a].push_back(1);
      }
    }
  }
  WallSample w;
  for (size_t k = 0; k < coords[2].size(); ++k)
    for (size_t j = 0; j < coords[1].size(); ++j)
      for (size_t i = 0; i < coords[0].size(); ++i)
        if (outside[0][i] || outside[1][j] || outside[2][k]) {
          w.x.push_back(make_vec3(float(coords[0][i]), float(coords[1][j]), float(coords[2][k])));
          w.volume.push_back(float(width[0][i] * width[1][j] * width[2][k]));
        }
  return w;
}

}  // namespace ferro
