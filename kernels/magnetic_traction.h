// The magnetic force as a free-surface traction (MagneticTraction_Rosensweig1985;
// [magnetics] force = "traction"; the issue-15 "boundary condition" route).
//
// Why: with M collinear with H (the linear and Langevin laws, M = chi(H) H), the Kelvin force
// density is mu0 (M.grad) H = grad p_m, p_m(H) = mu0 int_0^H M dh (the fluid-magnetic
// pressure, Rosensweig 1985 Sec. 5.2): a gradient. So the pressure p' = p* - p_m carries it,
// and the liquid moves as under no magnetic body force at all, with the magnetic stress in
// its free-surface condition alone (Rosensweig's boundary condition, Sec. 5.3):
//   p' = p_0 - T,   T = p_m(|H|) + mu0 (M.n)^2 / 2   (H, M: just inside the surface).
// Adding a constant to p' changes nothing, so the liquid's pressure is p' + T_max - p_0 and the
// free surface is pressed with A = T_max - T >= 0 (T_max: the largest T on the surface now):
// the liquid is never under tension, and a flat layer in a uniform field is pressed by nothing
// at all (T is the same everywhere on it). Where a crest draws more field, T rises and A falls,
// and the liquid flows into the crest: the normal-field instability in its classical form.
// The push is the ambient-pressure term (kernels/ambient_pressure.h) with the particle's own A
// over that term's lattice push per area; it acts where the colour gradient is nonzero (the
// free surface), and is 0 in the bulk. Its pair sum has an energy at the free surface, like the
// ambient term's (docs/physics.md), but in proportion to A, not to a pressure larger than every
// pull. T is taken at the surface above a particle, on free-surface particles only, and
// averaged over them at the kernel's scale (engine/stages/magnetics_stages.cpp says why).
// Fluid-magnetic pressure: linear chi H^2 / 2; Langevin M = Ms L(3 chi H / Ms):
//   p_m = mu0 Ms^2 / (3 chi) ln(sinh(xi) / xi), xi = 3 chi H / Ms.
#pragma once
#include <math.h>

#include "kernels/ambient_pressure.h"
#include "kernels/hd.h"
#include "kernels/magnetization.h"
#include "kernels/vec.h"

namespace ferro {

struct MagneticTractionParams {
  MagnetizationLaw law;
  // mu0 Mn^2 / 2 comes from the fluid's own field (the jump of H across the surface): with
  // magnetics.solver = "none" (M = chi H_ext, H continuous) it is left out, as the Kelvin force
  // of that solver leaves it out.
  bool normal_term = true;
  // The free surface, for T_max: where |grad c| H is at least this (a choice: particles one or
  // two layers from a free surface; Marrone's scan then keeps those at the surface itself).
  float surface_gradient = 0.5f;
  // 1 / the ambient term's push per area over its pressure on a flat lattice surface (0.92 for
  // the cubic kernel at support 2: engine/simulation.cpp, ambient_push_per_area)
  float inv_push = 1.0f;
};

// Per-precision pieces of fluid_magnetic_pressure: the kernels use float, the host's bound on
// the magnetic pressure (engine/simulation.cpp, magnetic_pressure_bound) double.
FERRO_HD inline float mu0_of(float) { return 1.25663706e-6f; }
FERRO_HD inline double mu0_of(double) { return 4e-7 * 3.14159265358979; }
FERRO_HD inline float log_of(float x) { return logf(x); }
FERRO_HD inline double log_of(double x) { return log(x); }
FERRO_HD inline float sinh_of(float x) { return sinhf(x); }
FERRO_HD inline double sinh_of(double x) { return sinh(x); }
FERRO_HD inline float series_below(float) { return 1e-2f; }  // xi^2/6 there: error xi^2/30
FERRO_HD inline double series_below(double) { return 1e-4; }

// p_m(h) = mu0 int_0^h M dh (Pa) at field magnitude h (A/m), for susceptibility chi and
// saturation Ms (A/m; 0: the linear law).
template <class R>
FERRO_HD inline R fluid_magnetic_pressure(R chi, R Ms, R h) {
  const R mu0 = mu0_of(R(0));
  if (Ms <= R(0)) return R(0.5) * mu0 * chi * h * h;
  const R xi = R(3) * chi * h / Ms;
  R lnsh;  // ln(sinh(xi) / xi)
  if (xi < series_below(R(0)))
    lnsh = xi * xi / R(6);
  else if (xi > R(20))
    lnsh = xi - log_of(R(2) * xi);
  else
    lnsh = log_of(sinh_of(xi) / xi);
  return mu0 * Ms * Ms / (R(3) * chi) * lnsh;
}

FERRO_HD inline float fluid_magnetic_pressure(const MagnetizationLaw& law, float h) {
  return fluid_magnetic_pressure<float>(law.chi, law.Ms, h);
}

// T = p_m(|H|) + mu0 (M.n)^2 / 2 (Pa) where the field inside is H, with M = chi_sec(|H|) H the
// law's magnetization there (what a converged solve gives) and n = g / |g| (the colour
// gradient g; no normal term where g is 0).
FERRO_HD inline float magnetic_traction(const MagneticTractionParams& t, Vec3 H, Vec3 g) {
  const float mu0 = 1.25663706e-6f;
  const float h = sqrtf(dot(H, H)), g2 = dot(g, g);
  float p = fluid_magnetic_pressure(t.law, h);
  if (t.normal_term && g2 > 0.0f) {
    const float mn = secant_susceptibility(t.law, h) * dot(H, g) / sqrtf(g2);
    p += 0.5f * mu0 * mn * mn;
  }
  return p;
}

// Distance (m) from a particle to its free surface along n = -g / |g|: (c - iso) / |g| for the
// colour c at the particle, the colour level iso the output reconstructs as the surface,
// clamped to [0, max_delta].
FERRO_HD inline float surface_distance(float c, Vec3 g, float iso, float max_delta) {
  const float gn = sqrtf(dot(g, g));
  if (gn <= 0.0f) return 0.0f;
  const float d = (c - iso) / gn;
  return d < 0.0f ? 0.0f : (d > max_delta ? max_delta : d);
}

}  // namespace ferro
