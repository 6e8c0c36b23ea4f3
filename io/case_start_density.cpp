// The fluid's start positions (io/case.h, for_each_fluid_point: the one sampling rule) and the
// start density where blocks meet (max_start_density_ratio: the loader refuses a compressed
// start). Kept apart from io/case_geometry.cpp, whose Eigen Vec3 would clash with the kernels'
// float Vec3 that the SPH kernel brings.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

#include "io/case.h"
#include "kernels/sph_kernel.h"

namespace ferro {

namespace {
// Cells of side s keyed by their integer coordinates (21 bits each).
int64_t cell_key(int64_t i, int64_t j, int64_t k) {
  return (i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42);
}
int64_t cell_of(double v, double s) { return static_cast<int64_t>(std::floor(v / s)); }
}  // namespace

void for_each_fluid_point(const Case& c, const double* lo_region, const double* hi_region,
                          const std::function<void(const float* x, int block)>& emit) {
  const double s = c.fluid.spacing;
  // No point closer than half a spacing to a wall (the walls' first layer then sits a whole
  // spacing away, as inside the lattice); the small tolerance keeps the points of a block that
  // starts at a wall.
  const double margin = 0.5 * s * (1 - 1e-6), r = 0.5 * s;  // r: closer than this is dropped
  std::vector<std::array<float, 3>> kept;
  std::unordered_map<int64_t, std::vector<int>> cells;
  const auto near_kept = [&](double x, double y, double z) {
    const int64_t ci = cell_of(x, s), cj = cell_of(y, s), ck = cell_of(z, s);
    for (int64_t k = ck - 1; k <= ck + 1; ++k)
      for (int64_t j = cj - 1; j <= cj + 1; ++j)
        for (int64_t i = ci - 1; i <= ci + 1; ++i) {
          auto it = cells.find(cell_key(i, j, k));
          if (it == cells.end()) continue;
          for (int n : it->second) {
            const double dx = kept[n][0] - x, dy = kept[n][1] - y, dz = kept[n][2] - z;
            if (dx * dx + dy * dy + dz * dz < r * r) return true;
          }
        }
    return false;
  };
  for (size_t bi = 0; bi < c.fluid.blocks.size(); ++bi) {
    const FluidBlock& b = c.fluid.blocks[bi];
    const bool box = b.shape == FluidBlock::Shape::Box;
    double lo[3];
    long long i0[3], i1[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = box ? b.min[a] : b.center[a] - b.radius;
      const long long n =
          (long long)block_lattice_points(box ? b.max[a] - b.min[a] : 2 * b.radius, s, box);
      i0[a] = 0;
      i1[a] = n - 1;
      if (lo_region) {  // only the lattice indices within [lo_region, hi_region]
        i0[a] = std::max(0LL, (long long)std::floor((lo_region[a] - lo[a]) / s - 0.5));
        i1[a] = std::min(n - 1, (long long)std::ceil((hi_region[a] - lo[a]) / s - 0.5));
      }
    }
    for (long long k = i0[2]; k <= i1[2]; ++k)
      for (long long j = i0[1]; j <= i1[1]; ++j)
        for (long long i = i0[0]; i <= i1[0]; ++i) {
          const double p[3] = {lo[0] + (i + 0.5) * s, lo[1] + (j + 0.5) * s, lo[2] + (k + 0.5) * s};
          if (!box) {
            const double dx = p[0] - b.center[0], dy = p[1] - b.center[1], dz = p[2] - b.center[2];
            if (dx * dx + dy * dy + dz * dz > b.radius * b.radius) continue;
          }
          bool wall = false;
          for (int a = 0; a < 3; ++a)
            wall |= p[a] < c.domain.min[a] + margin || p[a] > c.domain.max[a] - margin;
          if (wall || near_kept(p[0], p[1], p[2])) continue;
          cells[cell_key(cell_of(p[0], s), cell_of(p[1], s), cell_of(p[2], s))].push_back(
              int(kept.size()));
          kept.push_back({float(p[0]), float(p[1]), float(p[2])});
          emit(kept.back().data(), int(bi));
        }
  }
}

double max_start_density_ratio(const Case& c, int* block, int* other) {
  *block = *other = -1;
  const size_t nb = c.fluid.blocks.size();
  const double s = c.fluid.spacing;
  if (nb < 2 || !(s > 0)) return 1;
  const SphKernel K =
      SphKernel::make(c.sph.kernel == "wendland" ? KernelType::Wendland : KernelType::Cubic,
                      float(c.sph.support * s));
  const double H = K.H;
  // A block's bounding box, and where two of them come within H of each other.
  struct Box {
    double lo[3], hi[3];
  };
  auto bounds = [&](const FluidBlock& b) {
    Box r;
    for (int a = 0; a < 3; ++a) {
      const bool box = b.shape == FluidBlock::Shape::Box;
      r.lo[a] = box ? b.min[a] : b.center[a] - b.radius;
      r.hi[a] = box ? b.max[a] : b.center[a] + b.radius;
    }
    return r;
  };
  std::vector<Box> zones;
  for (size_t i = 0; i < nb; ++i)
    for (size_t j = i + 1; j < nb; ++j) {
      const Box a = bounds(c.fluid.blocks[i]), b = bounds(c.fluid.blocks[j]);
      Box z;
      bool empty = false;
      for (int k = 0; k < 3; ++k) {
        z.lo[k] = std::max(a.lo[k], b.lo[k]) - H;
        z.hi[k] = std::min(a.hi[k], b.hi[k]) + H;
        empty |= z.lo[k] > z.hi[k];
      }
      if (!empty) zones.push_back(z);
    }
  if (zones.empty()) return 1;
  // An undisturbed lattice has exactly the rest density.
  const double full = lattice_kernel_sum(K, s);
  double worst = 1;
  for (const Box& z : zones) {
    // The sampled points of every block within H of the zone.
    std::vector<std::array<double, 3>> pts;
    std::vector<int> owner;
    std::unordered_map<int64_t, std::vector<int>> cells;
    const double lo[3] = {z.lo[0] - H, z.lo[1] - H, z.lo[2] - H},
                 hi[3] = {z.hi[0] + H, z.hi[1] + H, z.hi[2] + H};
    for_each_fluid_point(c, lo, hi, [&](const float* x, int block) {
      cells[cell_key(cell_of(x[0], s), cell_of(x[1], s), cell_of(x[2], s))].push_back(
          int(pts.size()));
      pts.push_back({x[0], x[1], x[2]});
      owner.push_back(block);
    });
    // Fluid-only density of the points inside the zone.
    const int reach = int(std::ceil(H / s));
    for (size_t a = 0; a < pts.size(); ++a) {
      const auto& p = pts[a];
      bool inside = true;
      for (int d = 0; d < 3; ++d) inside &= p[d] >= z.lo[d] && p[d] <= z.hi[d];
      if (!inside) continue;
      const int64_t ci = cell_of(p[0], s), cj = cell_of(p[1], s), ck = cell_of(p[2], s);
      double sum = 0;
      int meets = -1;
      for (int64_t k = ck - reach; k <= ck + reach; ++k)
        for (int64_t j = cj - reach; j <= cj + reach; ++j)
          for (int64_t i = ci - reach; i <= ci + reach; ++i) {
            auto it = cells.find(cell_key(i, j, k));
            if (it == cells.end()) continue;
            for (int q : it->second) {
              const double dx = pts[q][0] - p[0], dy = pts[q][1] - p[1], dz = pts[q][2] - p[2];
              const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
              if (r >= H) continue;
              sum += K.W(float(r));
              if (owner[q] != owner[a] && r < s) meets = owner[q];
            }
          }
      const double ratio = sum / full;
      if (ratio > worst) {  // name the later block of the two (it was placed over the other)
        worst = ratio;
        *block = std::max(owner[a], meets);
        *other = meets < 0 ? -1 : std::min(owner[a], meets);
      }
    }
  }
  return worst;
}

}  // namespace ferro
