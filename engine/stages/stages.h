// The stage functions of a step, one per row of the registry (engine/stages/registry.cpp),
// defined by family: sph_wcsph.cpp (shared SPH stages and WCSPH), sph_dfsph.cpp,
// magnetics_stages.cpp, seeds.cpp. Free functions: CUDA extended lambdas need a public, named
// enclosing function. Tests and benchmarks call a few directly.
#pragma once

namespace ferro {

class Simulation;
struct Exec;
struct Vec3;

// distributed.cpp: built only when MPI ranks share the fluid (SimParams::ranks > 1).
void stage_domain_exchange(Simulation& sim);  // migrate, rebalance, send the ghosts
void stage_halo_density(Simulation& sim);     // ghosts' rho and p from their owners

// sph_wcsph.cpp: stages both solvers build (the neighbour sort; Akinci normals and surface
// tension; gravity, wall contact and viscosity without pressure, DFSPH's non-pressure
// accelerations; the CFL step on velocity alone, DFSPH's) and WCSPH's own.
void stage_sort(Simulation& sim);
void stage_density(Simulation& sim);
void stage_normals(Simulation& sim);
void stage_forces(Simulation& sim);
void stage_nonpressure_forces(Simulation& sim);
void stage_surface_tension(Simulation& sim);
void stage_ambient_pressure(Simulation& sim);
// How much liquid covers each wall sample (BoundaryState::wet; the ambient and traction terms).
void ambient_wall_wetness(Simulation& sim);
void stage_timestep(Simulation& sim);
void stage_timestep_velocity(Simulation& sim);
void stage_integrate(Simulation& sim);
// Largest |v| and |a| of n particles (+inf if any is not finite); sv, sa: n floats of scratch
// that then hold each particle's |v| and |a|. mask (optional): particles with 0 count as at
// rest (a distributed run's ghosts).
void max_speed_and_accel(const Exec& ex, const Vec3* v, const Vec3* a, int n, float* sv, float* sa,
                         double& vmax, double& amax, const float* mask = nullptr);
// The maximum (of non-negative values; 0 when there are none) and the sum of v over the local
// fluid's particles, across ranks over every rank's owned ones (ghosts are their owners'):
// collectives then, plain reductions on one rank.
double owned_max(Simulation& sim, const float* v);
double owned_sum(Simulation& sim, const float* v);

// sph_dfsph.cpp: density and alpha; the divergence solve (corrects v, records its iterations in
// sim.dfsph()); the density solve; the split integrator.
void stage_dfsph_density_alpha(Simulation& sim);
void stage_dfsph_divergence_solve(Simulation& sim);
void stage_dfsph_density_solve(Simulation& sim);
void stage_integrate_velocity(Simulation& sim);
void stage_integrate_position(Simulation& sim);
// out[i] = a[i] + the pressure acceleration of DFSPH's stored kappa (for the seeds).
void dfsph_acceleration_with_pressure(Simulation& sim, Vec3* out);

// magnetics_stages.cpp: built only for cases with magnets.
void stage_magnet_motion(Simulation& sim);
void stage_magnetization(Simulation& sim);
void stage_magnetic_force(Simulation& sim);
void stage_magnetic_traction(Simulation& sim);
void stage_body_contact(Simulation& sim);

// seeds.cpp: built only for cases with [spikes].
void stage_seed_count(Simulation& sim);      // spawn / retire at update times (host decisions)
void stage_seed_density(Simulation& sim);    // seeds' mass into the fluid density
void stage_seed_forces(Simulation& sim);     // seed accelerations, field at the seeds
void stage_seed_integrate(Simulation& sim);  // seeds move, weights ramp

}  // namespace ferro
