// Density by the continuity equation with density diffusion (Density_Continuity_Molteni2009):
//   D rho_i / Dt = sum_j m_j (v_i - v_j) . grad W_ij + sum_b Psi_b v_i . grad W_ib
//                + delta h c sum_j (m_j / rho_j) 2 (rho_j - rho_i + rho_ji^H) (x_j - x_i) . grad
//                W_ij
//                  / |x_ij|^2
// (the first sum: Monaghan 1992; the diffusion: Molteni & Colagrossi 2009, Comput. Phys. Commun.
// 180, 861; rho_ji^H = rho0 g . (x_j - x_i) / c^2, the hydrostatic density difference, as in
// Fourtakas et al. 2019 (DualSPHysics' DDT 2), so that the term does not diffuse the
// hydrostatic gradient and sink the liquid).
//
// Why (issue 15): a magnetized liquid must carry a tension just under its free surface
// (mu0 Mn^2/2 + mu0 int M dH, up to kPa). With summation the density of a surface particle is
// deficient (a truncated kernel), so a Tait pressure that may go negative makes the whole
// surface layer a tense skin, and the summed liquid needs p >= 0 there. The ambient-pressure
// route (kernels/ambient_pressure.h) carries the pull at p >= 0 but has the same skin inside
// its pair sums: a spurious surface tension of about 0.5 p_a s (docs/physics.md). A density
// that evolves by the continuity equation is not deficient at a free surface (it starts at
// rho0 and changes only by compression), so the Tait pressure may go negative down to the
// ambient pressure, -p_a (cavitation: the liquid's absolute pressure reaches 0), the surface
// sits at gauge 0, and the liquid carries the pull without a skin. The pair term of negative
// pressures gets Monaghan's artificial stress against the tensile instability
// (kernels/pressure_force.h).
#pragma once
#include "kernels/sph_kernel.h"

namespace ferro {

struct ContinuityParams {
  float delta_hc = 0;      // m^2/s: delta h c, delta = 0.1 (Molteni & Colagrossi), h = H / 2
  float rho0_over_c2 = 0;  // s^2/m^2: for the hydrostatic density difference
  Vec3 gravity{0, 0, 0};   // m/s^2
  float eps_r2 = 0;        // m^2: keeps 1 / |x_ij|^2 finite, as the viscosity does
};

// Fluid neighbour j: the compression and the diffusion terms. d = x_i - x_j, gw = grad_i W_ij.
FERRO_HD inline float continuity_rate_fluid(const ContinuityParams& c, float mj, float rhoi,
                                            float rhoj, Vec3 vij, Vec3 d, float r2, Vec3 gw) {
  const float hyd = c.rho0_over_c2 * dot(c.gravity, d);  // rho_j^H - rho_i^H
  const float diff =
      c.delta_hc * (mj / rhoj) * 2.0f * (rhoj - rhoi + hyd) * (-dot(d, gw)) / (r2 + c.eps_r2);
  return mj * dot(vij, gw) + diff;
}

// Wall neighbour b (Akinci's Psi_b; walls at rest).
FERRO_HD inline float continuity_rate_boundary(float psi_b, Vec3 vi, Vec3 gw) {
  return psi_b * dot(vi, gw);
}

}  // namespace ferro
