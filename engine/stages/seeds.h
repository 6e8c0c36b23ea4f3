// Seeds (paper Sec. 3.1, Ishikawa et al. 2013): light SPH particles on the liquid surface, one
// per spike, whose number follows the field and which repel each other (Lennard-Jones) and are
// drawn to the magnet's central field line. Physics terms: kernels/seed_forces.h,
// kernels/seed_lj.h. Built only for cases with [spikes].
#pragma once
#include <limits>
#include <vector>

#include "engine/state.h"
#include "io/point_data.h"
#include "kernels/buffer.h"
#include "kernels/seed_forces.h"
#include "kernels/sph_kernel.h"
#include "kernels/vec.h"

namespace ferro {

class Simulation;
struct SimParams;

// Distance from each seed to its nearest other seed of weight > 0 (m; Eq. 5's d_min); a lone
// seed gets sqrt(2) sigma, the LJ equilibrium spacing.
std::vector<float> seed_nearest_distances(const SeedHost& h, const SimParams& P);

// Spike amplitude C0 (m) of a seed: w beta |H| (Eq. 4), capped so that the tip 3 C0 stays within
// spikes.aspect times its spacing d (observed Rosensweig spikes are about as tall as their
// spacing; Eq. 4 alone grows without bound near a strong magnet).
float spike_amplitude(float w, float H, float d, const SimParams& P);

// The host copy of the seeds with H the field outside the liquid: the total field (magnets and
// the fluid's smoothed dipoles, the field lines' evaluator) one support radius out along each
// seed's normal (at the seed itself when it has none). It orients the spikes and sets C0.
// (The step's own estimate, H_in + (M.n) n from the interpolated fluid, leans ~2 degrees short
// of it in an oblique field: the surface particles' M reads high.)
SeedHost seeds_with_outside_field(const Simulation& sim);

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
// Across ranks a collective: supercritical_area is over every rank's owned particles.
SurfaceProbe probe_surface(Simulation& sim);
// The probe's calibration: m^2 of flat lattice surface per unit V |grad c| (kernel K, spacing s,
// particle volume V), so a flat layer's top counts its true area.
double seed_area_factor(const SphKernel& K, double s, double V);

}  // namespace ferro
