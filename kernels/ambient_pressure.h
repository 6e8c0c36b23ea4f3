// The ambient pressure on the free surface (AmbientPressure_Monaghan2000).
//
// Why: a magnetized liquid is pulled out at its free surface by the magnetic normal traction
// mu0 Mn^2 / 2 (plus mu0 int M dH, Rosensweig 1985 Sec. 5.3), and a real ferrofluid balances it
// with a pressure below ambient just under the surface: 1 atm of ambient pressure leaves it far
// from tension. WCSPH clamps p >= 0 (kernels/eos_tait.h) and DFSPH corrects compression only
// (kernels/dfsph.h), so a liquid at gauge pressure 0 cannot carry the pull and swells. We give
// the liquid an ambient pressure p_a (Pa, larger than the pull the magnets can build): the
// gradient of a uniform pressure -p_a, summed in SPH with the rest density rho0 (the summed
// densities at the surface are deficient and would inflate it),
//   a_i += 2 p_a / rho0^2 [ sum_j m_j (1 - eps f_ij^n) grad W_ij
//                         + sum_b wet_b Psi_b (1 - eps f_ib^n) grad W_ib ],
// vanishes where the kernel is full (the bulk, and beside wet walls, which count as liquid at
// the same pressure) and pushes the free surface inward with about p_a per area, as the
// surroundings do; the pair terms are symmetric, so momentum is conserved.
// The liquid's own pressure then settles at p_a plus the hydrostatic part, and a magnetic pull
// lowers it, never below 0 while the pull stays under p_a: neither solver needs a tension, and
// WCSPH's and DFSPH's pressures keep their meaning (gauge above the ambient minus p_a).
// The pair term is attractive between surface neighbours (a tension), which lets them pair up
// (the tensile instability); Monaghan's artificial stress (Monaghan 2000, J. Comput. Phys. 159,
// 290; Gray, Monaghan & Swift 2001) removes that: the factor 1 - eps f^n, f = W(r) / W(dp) at
// the particle spacing dp, n = 4, eps = 0.2, turns the pull into a push below r ~ 0.6 dp.
#pragma once
#include "kernels/grid.h"
#include "kernels/sph_kernel.h"

namespace ferro {

struct AmbientPressureParams {
  float p = 0;            // Pa, ambient pressure on the free surface
  float eps = 0.2f;       // Monaghan 2000's epsilon
  float inv_Wdp = 0;      // 1 / W(dp), m^3: the spacing's kernel value, for f = W(r) / W(dp)
  float inv_rho0 = 0;     // 1 / rho0, m^3/kg
  float inv_wet_ref = 0;  // 1 / (the liquid's kernel sum at a wall sample under a full liquid)
};

// How wet a wall sample is: the liquid's kernel sum at it, sum_f (m_f / rho0) W, over that of a
// flat wall's first layer under liquid (0 dry, 1 wet). Only wet walls count as liquid at the
// ambient pressure: a dry wall above the surface counted so would pull the liquid up it.
FERRO_HD inline float ambient_wetness(float sum_vw, const AmbientPressureParams& a) {
  const float w = sum_vw * a.inv_wet_ref;
  return w < 1.0f ? w : 1.0f;
}

// Monaghan's artificial-stress factor 1 - eps f^4 for one pair at kernel value w.
FERRO_HD inline float ambient_stress_factor(float w, const AmbientPressureParams& a) {
  const float f = w * a.inv_Wdp, f2 = f * f;
  return 1.0f - a.eps * f2 * f2;
}

// Fluid neighbour j (mass mj) of particle i, at kernel value w and gradient gw.
FERRO_HD inline Vec3 ambient_acc_fluid(const AmbientPressureParams& a, float mj, float w, Vec3 gw) {
  const float s = 2.0f * a.p * mj * a.inv_rho0 * a.inv_rho0;
  return (s * ambient_stress_factor(w, a)) * gw;
}

// Wall neighbour b (Akinci's Psi_b, wetness wet): a wet wall as liquid at the same pressure.
FERRO_HD inline Vec3 ambient_acc_boundary(const AmbientPressureParams& a, float psi_b, float wet,
                                          float w, Vec3 gw) {
  const float s = 2.0f * a.p * psi_b * wet * a.inv_rho0 * a.inv_rho0;
  return (s * ambient_stress_factor(w, a)) * gw;
}

// The whole term on fluid particle i at xi: its fluid neighbours (fg, mass each) and the wall
// samples (bg, Psi_b, wetness) within the support. Shared by the ambient stage and the traction
// stage (kernels/magnetic_traction.h), which sets a.p per particle.
FERRO_HD inline Vec3 ambient_acc(const AmbientPressureParams& a, const SphKernel& K, float mass,
                                 const GridView& fg, const GridView& bg, const float* psi,
                                 const float* wet, int i, Vec3 xi) {
  const float H2 = K.H * K.H;
  Vec3 acc{0, 0, 0};
  for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
    if (j == i) return;
    const float r = sqrtf(r2);
    acc += ambient_acc_fluid(a, mass, K.W(r), K.gradW(d, r));
  });
  for_each_neighbor(bg, xi, H2, [&](int j, Vec3 d, float r2) {
    const float r = sqrtf(r2);
    acc += ambient_acc_boundary(a, ldg(psi + j), ldg(wet + j), K.W(r), K.gradW(d, r));
  });
  return acc;
}

}  // namespace ferro
