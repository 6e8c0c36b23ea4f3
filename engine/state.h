// Particle state as structure-of-arrays buffers in the backend's memory space.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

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
  Buffer<float> wet;  // AmbientPressure only: how much liquid covers the sample, 0..1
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

// Seeds ([spikes], engine/stages/seeds.cpp): light surface particles, one per spike.
// Seed arrays live in the backend's memory, sized to max_seeds; n of them are in use.
struct SeedState {
  int n = 0;
  int capacity = 0;
  Buffer<Vec3> x, v, a;        // m, m/s, m/s^2
  Buffer<Vec3> H;              // field just outside the surface at the seed (A/m): H_in + (M.n) n
  Buffer<Vec3> normal;         // outward unit surface normal at the seed (colour gradient)
  Buffer<Vec3> anchor;         // method "fixed": the lateral place the seed keeps
  Buffer<float> w, rate;       // weight in [0, 1] and its rate (1/s)
  Buffer<float> Mrel;          // |M.n| / M_c at the seed (interpolated; |M| off the surface)
  Buffer<float> rho;           // the seed's density as a fluid particle would see it, kg/m^3
  Buffer<float> speed, accel;  // scratch of the time-step bound: |v|, |a| (m/s, m/s^2)
  Buffer<int32_t> id;          // creation order
  Buffer<uint32_t> rho_fixed;  // per fluid particle: the seeds' density (kSeedRhoFixed units)
  int next_id = 0;
  double next_update = 0;  // s, time of the next count update
  bool placed = false;     // method "fixed": seeds placed (once)
  // One record per count update: the rule's inputs and outcome (run.json, tests).
  struct Update {
    double t = 0;
    int seeds = 0;      // seeds not retiring after the update
    double target = 0;  // supercritical area / hexagonal cell area
    double area = 0;    // m^2, supercritical free-surface area
    int spawned = 0, retired = 0;
  };
  std::vector<Update> history;
  double dt_bound = std::numeric_limits<double>::infinity();
};

// Host copy of the live seeds, in slot order.
struct SeedHost {
  std::vector<Vec3> x, v, H, normal, anchor;
  std::vector<float> w, rate, Mrel, rho;
  std::vector<int32_t> id;
  int n() const { return int(x.size()); }
};
SeedHost seeds_to_host(const SeedState& s);
void seeds_from_host(SeedState& s, Backend b, const SeedHost& h);

}  // namespace ferro
