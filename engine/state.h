// Particle state as structure-of-arrays buffers in the backend's memory space.
#pragma once
#include <cstdint>

#include "kernels/buffer.h"
#include "kernels/grid.h"
#include "kernels/vec.h"

namespace ferro {

// A set of particles sorted by grid cell (counting sort), with its cell table.
struct SortedGrid {
  GridParams params;
  Buffer<uint32_t> cell_start;  // cells()+1
  Buffer<uint32_t> key, rank, perm, count;
  GridView view(const Vec3* sorted_x) const {
    return GridView{params, cell_start.data(), sorted_x};
  }
};

struct FluidState {
  int n = 0;
  Buffer<Vec3> x, v, a;              // m, m/s, m/s^2
  Buffer<float> rho, p;              // kg/m^3, Pa
  Buffer<int32_t> id;                // particle identity (creation order), follows the particle
  Buffer<Vec3> normal;               // Akinci 2013 smoothed normals (only with surface tension)
  Buffer<float> scratch1, scratch2;  // per-particle reduction inputs
  Buffer<Vec3> tmp3;                 // gather scratch for reordering
  Buffer<int32_t> tmpi;
  SortedGrid grid;
};

struct BoundaryState {
  int n = 0;
  Buffer<Vec3> x;     // sorted by cell once at start
  Buffer<float> psi;  // Akinci 2012 Psi_b = rho0 V_b, kg
  SortedGrid grid;
};

// What the iterations of one kind of pressure solve did over a run (final errors are the
// solve's own average measure, relative: see kernels/dfsph.h).
struct PressureSolveStats {
  long long solves = 0, total_iterations = 0, unconverged = 0;  // unconverged: hit the cap
  int most_iterations = 0;                                      // of one solve
  double sum_error = 0, max_error = 0;                          // final average errors
  void add(int iterations, double error, bool converged) {
    solves++;
    total_iterations += iterations;
    most_iterations = iterations > most_iterations ? iterations : most_iterations;
    sum_error += error;
    max_error = error > max_error ? error : max_error;
    unconverged += !converged;
  }
};

// DFSPH's per-particle state ([sph] solver = "dfsph"); kappa and kappa_v follow the particles
// through the sort (the next step's warm start) and go into checkpoints.
struct DfsphState {
  Buffer<float> alpha;    // m^8/kg^2, this step's factor (kernels/dfsph.h)
  Buffer<float> kappa;    // dt^2 kappa of the last density solve, m^5/kg
  Buffer<float> kappa_v;  // dt kappa of the last divergence solve, m^5/(kg s)
  PressureSolveStats density, divergence;
};

}  // namespace ferro
