// Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed particle
// hydrodynamics", SCA; 2017, "Divergence-free SPH for incompressible and highly viscous
// fluids", TVCG), with Akinci et al. 2012 boundary particles (Psi_b as the wall's mass).
//
// Pressure is carried as kappa = p / rho^2, so the pressure acceleration is the symmetric one
// of kernels/pressure_force.h with kappa in place of p/rho^2:
//   a_i = -sum_j m_j (kappa_i + kappa_j) grad W_ij - sum_b Psi_b kappa_i grad W_ib.
// The density rate is Drho_i/Dt = sum_j m_j v_ij . grad W_ij + sum_b Psi_b v_i . grad W_ib
// (walls at rest). Changing kappa_i alone by dk over a step dt changes Drho_i/Dt by
// -dt dk (|G_i|^2 + sum_j |m_j grad W_ij|^2), G_i = sum_j m_j grad W_ij + sum_b Psi_b grad W_ib;
// alpha_i is the inverse of that bracket (Bender & Koschier 2017, Eq. 9, in masses).
// The solvers store kappa times dt^2 (density) and times dt (divergence): both are then
// independent of the step, as SPlisHSPlasH stores them for its warm start.
#pragma once
#include "kernels/pressure_force.h"
#include "kernels/sph_kernel.h"

namespace ferro {

struct DfsphParams {
  float density_tolerance = 1e-3f;     // average (rho* - rho0)/rho0 after the density solve
  float divergence_tolerance = 1e-3f;  // average (Drho/Dt) dt / rho0 after the divergence solve
  int max_iterations = 100;            // per solve
  bool divergence_solve = true;
  float alpha_eps = 0;     // (kg/m^4)^2: a smaller denominator (no neighbours) gives alpha = 0
  int min_neighbors = 20;  // fewer (fluid + wall) neighbours: no divergence correction
};

// Minimum iterations of each solve (SPlisHSPlasH's TimeStepDFSPH: 2 for density, 1 for
// divergence): the warm-started kappa is always refined at least once.
constexpr int kDfsphMinDensityIterations = 2;
constexpr int kDfsphMinDivergenceIterations = 1;
// Warm start (SPlisHSPlasH's TimeStepDFSPH): the last step's kappa where the particle is
// compressed again, else 0. SPlisHSPlasH halves it; the whole value, Bender & Koschier's
// initial guess (2017, Sec. 4.4), gave a 4x smaller density error on the dam break and a
// hydrostatic pressure profile centred on rho0 g depth instead of 8% low (measured).
constexpr float kDfsphWarmStart = 1.0f;
FERRO_HD inline float dfsph_warm_kappa(float stored, float residual) {
  return residual > 0.0f ? kDfsphWarmStart * stored : 0.0f;
}

// alpha_i from G_i (sum of m_j grad W_ij over fluid and Psi_b grad W_ib over walls) and
// sum_j |m_j grad W_ij|^2 over the fluid neighbours. m^8/kg^2.
FERRO_HD inline float dfsph_alpha(Vec3 G, float sum_sq, const DfsphParams& p) {
  const float den = dot(G, G) + sum_sq;
  return den > p.alpha_eps ? 1.0f / den : 0.0f;
}

// One neighbour's term of the density rate (kg/m^3/s): w = m_j (fluid) or Psi_b (wall, v_b = 0).
FERRO_HD inline float density_rate_term(float w, Vec3 vij, Vec3 gradW) {
  return w * dot(vij, gradW);
}

// Divergence residual (kg/m^3/s): the density rate, except at particles with too few
// neighbours to estimate a divergence (the free surface; SPlisHSPlasH does the same).
FERRO_HD inline float divergence_residual(float rate, int neighbors, const DfsphParams& p) {
  return neighbors < p.min_neighbors ? 0.0f : rate;
}

// Density residual (kg/m^3): predicted density rho* = rho + dt Drho/Dt minus rho0.
FERRO_HD inline float density_residual(float rho, float rate, float dt, float rho0) {
  return rho + dt * rate - rho0;
}

// What the solves' errors count: compression only (expansion at the free surface is no error).
FERRO_HD inline float dfsph_error(float residual) { return residual > 0.0f ? residual : 0.0f; }

// One Jacobi update of kappa (Bender & Koschier 2017, Alg. 2 and 3): its change, dt^2 kappa from
// a density error in kg/m^3, dt kappa from a divergence error in kg/m^3/s. The errors count
// compression only, so kappa >= 0: pressure only pushes.
FERRO_HD inline float dfsph_kappa_step(float error, float alpha) { return error * alpha; }

// Velocity change (times the factor the caller applies: 1 for dt kappa, 1/dt for dt^2 kappa)
// from fluid neighbour j and wall neighbour b: the pressure acceleration with kappa.
FERRO_HD inline Vec3 dfsph_dv_fluid(float mj, float ki, float kj, Vec3 gradW) {
  return pressure_acc_fluid(mj, ki, kj, gradW);
}
FERRO_HD inline Vec3 dfsph_dv_boundary(float psi_b, float ki, Vec3 gradW) {
  return pressure_acc_boundary(psi_b, ki, gradW);
}

// Pressure (Pa) of one step's solves: p = rho^2 (kappa_density + kappa_divergence) from the
// stored dt^2 kappa and dt kappa.
FERRO_HD inline float dfsph_pressure(float rho, float k_density_dt2, float k_div_dt, float dt) {
  return rho * rho * (k_density_dt2 / (dt * dt) + k_div_dt / dt);
}

}  // namespace ferro
