// The start density where fluid blocks meet (io/case.h, max_start_density_ratio): the loader
// refuses a compressed start. Kept apart from io/case_geometry.cpp, whose Eigen Vec3 would clash
// with the kernels' float Vec3 that the SPH kernel brings.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "io/case.h"
#include "kernels/sph_kernel.h"

namespace ferro {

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
  const double margin = 0.5 * s * (1 - 1e-6);
  for (const Box& z : zones) {
    // Points of every block within H of the zone, in block order, dropped as engine/scene.cpp
    // drops them (near a wall, or within s/2 of an earlier block's point).
    std::vector<std::array<double, 3>> pts;
    std::vector<int> owner;
    std::unordered_map<int64_t, std::vector<int>> cells;
    auto key = [&](double x, double y, double zz) {
      const int64_t i = int64_t(std::floor(x / s)), j = int64_t(std::floor(y / s)),
                    k = int64_t(std::floor(zz / s));
      return (i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42);
    };
    auto near = [&](const std::array<double, 3>& p, double r, int* who) {
      const int64_t ci = int64_t(std::floor(p[0] / s)), cj = int64_t(std::floor(p[1] / s)),
                    ck = int64_t(std::floor(p[2] / s));
      for (int64_t k = ck - 1; k <= ck + 1; ++k)
        for (int64_t j = cj - 1; j <= cj + 1; ++j)
          for (int64_t i = ci - 1; i <= ci + 1; ++i) {
            auto it = cells.find((i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42));
            if (it == cells.end()) continue;
            for (int n : it->second) {
              const double dx = pts[n][0] - p[0], dy = pts[n][1] - p[1], dz = pts[n][2] - p[2];
              if (dx * dx + dy * dy + dz * dz < r * r) {
                if (who) *who = owner[n];
                return true;
              }
            }
          }
      return false;
    };
    for (size_t bi = 0; bi < nb; ++bi) {
      const FluidBlock& b = c.fluid.blocks[bi];
      const bool box = b.shape == FluidBlock::Shape::Box;
      double lo[3];
      long long n[3], i0[3], i1[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = box ? b.min[a] : b.center[a] - b.radius;
        n[a] = (long long)block_lattice_points(box ? b.max[a] - b.min[a] : 2 * b.radius, s, box);
        // Only the lattice indices within H of the zone.
        i0[a] = std::max(0LL, (long long)std::floor((z.lo[a] - H - lo[a]) / s - 0.5));
        i1[a] = std::min(n[a] - 1, (long long)std::ceil((z.hi[a] + H - lo[a]) / s - 0.5));
      }
      for (long long k = i0[2]; k <= i1[2]; ++k)
        for (long long j = i0[1]; j <= i1[1]; ++j)
          for (long long i = i0[0]; i <= i1[0]; ++i) {
            const std::array<double, 3> p{lo[0] + (i + 0.5) * s, lo[1] + (j + 0.5) * s,
                                          lo[2] + (k + 0.5) * s};
            if (!box) {
              const double dx = p[0] - b.center[0], dy = p[1] - b.center[1],
                           dz = p[2] - b.center[2];
              if (dx * dx + dy * dy + dz * dz > b.radius * b.radius) continue;
            }
            bool skip = false;
            for (int a = 0; a < 3; ++a)
              skip |= p[a] < c.domain.min[a] + margin || p[a] > c.domain.max[a] - margin;
            if (skip || near(p, 0.5 * s, nullptr)) continue;
            cells[key(p[0], p[1], p[2])].push_back(int(pts.size()));
            pts.push_back(p);
            owner.push_back(int(bi));
          }
    }
    // Fluid-only density of the points inside the zone.
    const int reach = int(std::ceil(H / s));
    for (size_t a = 0; a < pts.size(); ++a) {
      const auto& p = pts[a];
      bool inside = true;
      for (int d = 0; d < 3; ++d) inside &= p[d] >= z.lo[d] && p[d] <= z.hi[d];
      if (!inside) continue;
      const int64_t ci = int64_t(std::floor(p[0] / s)), cj = int64_t(std::floor(p[1] / s)),
                    ck = int64_t(std::floor(p[2] / s));
      double sum = 0;
      int meets = -1;
      for (int64_t k = ck - reach; k <= ck + reach; ++k)
        for (int64_t j = cj - reach; j <= cj + reach; ++j)
          for (int64_t i = ci - reach; i <= ci + reach; ++i) {
            auto it = cells.find((i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42));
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
