// Initial particle sampling of a case: fluid blocks on a cubic lattice, container walls as
// boundary particles. Host-side, done once.
#pragma once
#include <vector>

#include "io/case.h"
#include "kernels/vec.h"

namespace ferro {

// A case-file vector (double) as a kernel vector (float).
inline Vec3 to_vec3(const Vec3d& v) { return make_vec3(float(v[0]), float(v[1]), float(v[2])); }

struct FluidSample {
  std::vector<Vec3> x, v;
};

// The blocks' particles by io's for_each_fluid_point (the rule of estimate_particles(); a point
// within s/2 of a wall or an earlier one is dropped, so the estimate is an upper bound).
FluidSample sample_fluid(const Case& c);

// Walls of the domain box: `layers` layers of particles outside each face, spaced ~s along
// the wall (adjusted so the wall is covered evenly), edges and corners included. Each sample
// carries the volume of its lattice cell (m^3).
struct WallSample {
  std::vector<Vec3> x;
  std::vector<float> volume;
};
WallSample sample_walls(const Case& c, int layers);

}  // namespace ferro
