// Topology checks of triangle meshes shared by the surface and spike tests.
#pragma once
#include <gtest/gtest.h>

#include <map>
#include <utility>

#include "engine/surface.h"

namespace ferro {

// Directed edges not matched by exactly one opposite twin: 0 for a closed, manifold,
// consistently oriented mesh (every undirected edge in two triangles, once each way).
inline int unpaired_edges(const SurfaceMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (size_t t = 0; t < m.triangles(); ++t)
    for (int e = 0; e < 3; ++e) directed[{m.tri[3 * t + e], m.tri[3 * t + (e + 1) % 3]}]++;
  int bad = 0;
  for (const auto& [e, count] : directed) {
    const auto rev = directed.find({e.second, e.first});
    if (count != 1 || rev == directed.end() || rev->second != 1) ++bad;
  }
  return bad;
}

inline void expect_closed_oriented(const SurfaceMesh& m) {
  EXPECT_EQ(unpaired_edges(m), 0) << "edges not shared by exactly two opposite triangles";
}

}  // namespace ferro
