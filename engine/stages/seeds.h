// Seeds (paper Sec. 3.1, Ishikawa et al. 2013): light SPH particles on the liquid surface, one
// per spike, whose number follows the field and which repel each other (Lennard-Jones) and are
// drawn to the magnet's central field line. Physics terms: kernels/seed_forces.h,
// kernels/seed_lj.h. Built only for cases with [spikes].
#pragma once
#include <limits>
#include <vector>

#include "io/point_data.h"
#include "kernels/buffer.h"
#include "kernels/seed_forces.h"
#include "kernels/sph_kernel.h"
#include "kernels/vec.h"

namespace ferro {

class Simulation;
struct SimParams;

// Seed arrays live in the backend's memory, sized to max_seeds; n of them are in use.
struct SeedState {
  int n = 0;
  int capacity = 0;
  Buffer<Vec3> x, v, a;        // m, m/s, m/s^2
  Buffer<Vec3> H;              // total field at the seed (A/m), interpolated from the particles
  Buffer<Vec3> normal;         // outward unit surface normal at the seed (colour gradient)
  Buffer<Vec3> anchor;         // method "fixed": the lateral place the seed keeps
  Buffer<float> w, rate;       // weight in [0, 1] and its rate (1/s)
  Buffer<float> Mrel;          // |M| / M_c at the seed (interpolated)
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

// The stages (engine/stages/seeds.cpp), in step order.
void stage_seed_count(Simulation& sim);      // spawn / retire at update times (host decisions)
void stage_seed_density(Simulation& sim);    // seeds' mass into the fluid density
void stage_seed_forces(Simulation& sim);     // seed accelerations, field at the seeds
void stage_seed_integrate(Simulation& sim);  // seeds move, weights ramp

// Distance from each seed to its nearest other seed of weight > 0 (m; Eq. 5's d_min); a lone
// seed gets sqrt(2) sigma, the LJ equilibrium spacing.
std::vector<float> seed_nearest_distances(const SeedHost& h, const SimParams& P);

// Spike amplitude C0 (m) of a seed: w beta |H| (Eq. 4), capped so that the tip 3 C0 stays within
// spikes.aspect times its spacing d (observed Rosensweig spikes are about as tall as their
// spacing; Eq. 4 alone grows without bound near a strong magnet).
float spike_amplitude(float w, float H, float d, const SimParams& P);

// Points with arrays weight, H, |H|, M_over_Mc, amplitude (C0, m), d_min (m), id.
PointCloud seed_cloud(const Simulation& sim);

// Per fluid particle (sorted order): free-surface area element (m^2, coarea estimate from the
// colour gradient, walls counted as fluid so only free surface counts), |M| / M_c, outward
// unit normal. Used by the count rule; exposed for tests.
struct SurfaceProbe {
  std::vector<float> area, Mrel;
  std::vector<Vec3> normal;
  double supercritical_area = 0;  // m^2, sum of area where Mrel >= 1
};
SurfaceProbe probe_surface(Simulation& sim);
// The probe's calibration: m^2 of flat lattice surface per unit V |grad c| (kernel K, spacing s,
// particle volume V), so a flat layer's top counts its true area.
double seed_area_factor(const SphKernel& K, double s, double V);

}  // namespace ferro
