#include "engine/scene.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace ferro {

FluidSample sample_fluid(const Case& c) {
  // The sampling rule lives in io (for_each_fluid_point), which the loader's start-density check
  // reads too.
  FluidSample out;
  for_each_fluid_point(c, nullptr, nullptr, [&](const float* x, int block) {
    out.x.push_back(make_vec3(x[0], x[1], x[2]));
    out.v.push_back(to_vec3(c.fluid.blocks[size_t(block)].velocity));
  });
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
