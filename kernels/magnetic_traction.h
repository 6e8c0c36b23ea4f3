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
// free surface is pressed with A = T_max - T >= 0 (T_max: the largest T on the surface now, one
// critical wavelength or more from the side walls where the surface reaches that far; A clipped
// at 0 nearer them):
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
#include "kernels/grid.h"
#include "kernels/hd.h"
#include "kernels/magnetization.h"
#include "kernels/sph_kernel.h"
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
  // m: T_max is taken over the free surface at least this far from the container's side walls
  // (the faces along gravity), when any is: the critical wavelength lambda_c (0: everywhere).
  // A magnet whose strongest field at the surface lies within lambda_c of a wall then presses
  // nothing there (A clipped at 0): a limit, docs/physics.md.
  // A finite layer's edge field raises T near its walls (a 9.6 mm APG512a layer at 18.9 mT:
  // 116 Pa within 2 mm of a wall, 87 Pa in its middle), and a T_max set there would press the
  // whole interior with the difference, whose spurious tension (about 0.5 A s, docs/physics.md)
  // stiffens the interior surface against the instability: at 2.4 mm spacing 0.05 N/m, 1.6
  // times APG512a's sigma. Near the walls A is then 0 where T exceeds T_max.
  float wall_margin = 0.0f;
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};         // m: the container (the domain box)
  bool side[3] = {false, false, false};  // the axes whose faces are side walls
};

// Distance (m) from x to the nearest side wall of the container; +inf-like when none.
FERRO_HD inline float side_wall_distance(const MagneticTractionParams& T, Vec3 x) {
  float d = 3.0e38f;
  const float xs[3] = {x.x, x.y, x.z}, lo[3] = {T.lo.x, T.lo.y, T.lo.z},
              hi[3] = {T.hi.x, T.hi.y, T.hi.z};
  for (int a = 0; a < 3; ++a)
    if (T.side[a]) d = fminf(d, fminf(xs[a] - lo[a], hi[a] - xs[a]));
  return d;
}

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

// The fluid's own field h (A/m) carried from particle i at xi to the free surface at xi + delta:
// h_i + G L^-1 delta, with G = sum_j V (h_j - h_i) (x) grad W_ij and L = sum_j V (x_j - x_i) (x)
// grad W_ij over the fluid neighbours (the renormalised SPH gradient, exact for a linear field
// on the one-sided neighbourhood of a surface particle). Why: a surface ripple of wavenumber k
// changes the field inside by M k zeta / (1 + r) e^(-k depth), so a particle half a spacing s
// under the surface sees e^(-k s/2) of the change that sets T there: a layer of APG512a at
// lambda_c / s = 4 saw 0.47 of the theory's dT / zeta, at 8 0.64 (the traction's averaging over
// the surface then 0.38 and 0.60). The correction is limited to half of |h_i|: a noisy gradient
// at a ragged surface must not set T. Singular L (a particle with too few neighbours): h_i.
FERRO_HD inline Vec3 own_field_at_surface(const SphKernel& K, const GridView& fg, const Vec3* h,
                                          float V, int i, Vec3 xi, Vec3 delta) {
  const Vec3 hi = h[i];
  float G[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, L[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for_each_neighbor(fg, xi, K.H * K.H, [&](int j, Vec3 d, float r2) {
    if (j == i) return;
    const Vec3 gw = V * K.gradW(d, sqrtf(r2));
    const Vec3 dh = ldg(h + j) - hi;
    const float dx[3] = {-d.x, -d.y, -d.z}, df[3] = {dh.x, dh.y, dh.z}, g[3] = {gw.x, gw.y, gw.z};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) G[a][b] += df[a] * g[b], L[a][b] += dx[a] * g[b];
  });
  // u = L^-1 delta by Cramer's rule.
  const float det = L[0][0] * (L[1][1] * L[2][2] - L[1][2] * L[2][1]) -
                    L[0][1] * (L[1][0] * L[2][2] - L[1][2] * L[2][0]) +
                    L[0][2] * (L[1][0] * L[2][1] - L[1][1] * L[2][0]);
  if (!(fabsf(det) > 1e-3f)) return hi;  // L is about the identity for a full neighbourhood
  const float b[3] = {delta.x, delta.y, delta.z};
  float u[3];
  for (int c = 0; c < 3; ++c) {
    float M[3][3];
    for (int a = 0; a < 3; ++a)
      for (int e = 0; e < 3; ++e) M[a][e] = e == c ? b[a] : L[a][e];
    u[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
            M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
            M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) /
           det;
  }
  Vec3 dhs{G[0][0] * u[0] + G[0][1] * u[1] + G[0][2] * u[2],
           G[1][0] * u[0] + G[1][1] * u[1] + G[1][2] * u[2],
           G[2][0] * u[0] + G[2][1] * u[1] + G[2][2] * u[2]};
  const float cap2 = 0.25f * dot(hi, hi), d2 = dot(dhs, dhs);
  if (d2 > cap2) dhs = sqrtf(cap2 / d2) * dhs;
  return hi + dhs;
}

}  // namespace ferro
