// Spike mapping (paper Sec. 3.2, Ishikawa et al. 2013): the reconstructed liquid surface is
// refined near each seed and displaced along the field there by the height field of Eq. 3-5
// (kernels/spike_height.h). Built only for cases with [spikes] and [surface].
#pragma once
#include <vector>

#include "engine/stages/seeds.h"
#include "engine/surface.h"
#include "kernels/exec.h"
#include "kernels/spike_height.h"

namespace ferro {

class Simulation;

// The seeds as the mapping sees them (weight > 0 and a field): direction of H turned out of
// the liquid, u toward the nearest other seed, C0 = spike_amplitude(), d its nearest distance.
std::vector<SpikeSeed> spike_seeds(const SeedHost& h, const SimParams& P);

struct SpikeMapStats {
  int seeds = 0;
  int passes = 0;
  size_t split_edges = 0;
  size_t displaced_vertices = 0;
  double max_displacement = 0;  // m
};

// Splits, in passes, every edge longer than d / refine whose midpoint lies within reach of a
// seed's disc (d that seed's wavelength). A split edge is split in both its triangles (the
// decision depends on the edge alone), so the mesh stays closed and manifold.
// The per-edge marks and the displacement run on ex's backend (the mesh travels there and back).
void refine_near_spikes(SurfaceMesh& m, const std::vector<SpikeSeed>& seeds, float refine,
                        SpikeMapStats* stats = nullptr, int max_passes = 10,
                        const Exec& ex = Exec{});

// Moves every vertex by the sum of the seeds' displacements along their directions, and gives
// each moved vertex the normal of the displaced surface (from central differences of the
// mapping in its tangent plane; the others keep theirs). Returns each vertex's displacement
// (m, signed along the field).
std::vector<float> displace_spikes(SurfaceMesh& m, const std::vector<SpikeSeed>& seeds,
                                   SpikeMapStats* stats = nullptr, const Exec& ex = Exec{});

// |H| (A/m) at points near the fluid: Shepard interpolation of the particles' field, the
// magnets' field where no particle is within the support. On the simulation's backend.
std::vector<float> field_magnitude_at(const Simulation& sim, const std::vector<Vec3>& p);

// Velocity (m/s) at points near the fluid: Shepard interpolation of the particles' velocities
// (zero where no particle is within the support).
std::vector<Vec3> velocity_at(const Simulation& sim, const std::vector<Vec3>& p);
// Adds the arrays a mesh export carries to a surface cloud, where it lacks them: "velocity" and,
// with magnets, "|H|" (at the cloud's points).
void add_surface_attributes(const Simulation& sim, PointCloud& pc);

// The frame's surface with spikes as a mesh, displaced (what `ferro bench accuracy` measures the
// seed mode's spikes on).
SurfaceMesh spiked_surface_mesh(const Simulation& sim, float cube, float iso,
                                SpikeMapStats* stats = nullptr);
// The same as DIR/surface.pvd's cloud (arrays normal, displacement, |H|); `undisplaced`, if
// given, receives the surface before mapping (arrays normal, |H|).
PointCloud spiked_surface_cloud(const Simulation& sim, float cube, float iso,
                                PointCloud* undisplaced = nullptr, SpikeMapStats* stats = nullptr);

}  // namespace ferro
