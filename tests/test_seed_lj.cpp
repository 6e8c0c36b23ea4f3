// Seed interaction (paper Eq. 1-2, read with the repulsive power winning up close) and the
// Rosensweig scales that size the spike pattern.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernels/seed_lj.h"

using namespace ferro;

TEST(SeedLJ, RepulsiveUpCloseWithItsMinimumAtSqrt2Sigma) {
  const SeedLJ P{1e-6f, 2e-3f, 8e-3f};
  const float deq = std::sqrt(2.0f) * P.sigma;
  const Vec3 ex{1, 0, 0};
  EXPECT_GT(seed_lj_force(P, 0.8f * deq * ex).x, 0.0f);  // pushed apart
  EXPECT_LT(seed_lj_force(P, 1.2f * deq * ex).x, 0.0f);  // drawn together (weakly)
  EXPECT_NEAR(seed_lj_force(P, deq * ex).x, 0.0f, 1e-9f);
  EXPECT_NEAR(seed_lj_potential(P, deq), -P.eps, 1e-4f * P.eps);  // depth eps
  // F = -dU/dr by central differences.
  for (float d : {1.5e-3f, 2.5e-3f, 4e-3f}) {
    const float h = 1e-3f * d;  // float U: a step well above its rounding
    const double fd =
        -(double(seed_lj_potential(P, d + h)) - seed_lj_potential(P, d - h)) / (2 * h);
    EXPECT_NEAR(seed_lj_force(P, d * ex).x, fd, 3e-3 * std::abs(fd) + 1e-12) << d;
  }
  EXPECT_EQ(seed_lj_force(P, 9e-3f * ex).x, 0.0f);  // past the cutoff
}

TEST(SeedLJ, TwoSeedsSettleAtTheEquilibriumSpacing) {
  // Two seeds of mass m released 0.85 deq apart, with damping (a velocity fraction lost per
  // step): they end at sqrt(2) sigma.
  const SeedLJ P{1e-6f, 2e-3f, 8e-3f};
  const float m = 1e-4f, damping = 0.01f;
  Vec3 x0{0, 0, 0}, x1{0.85f * std::sqrt(2.0f) * P.sigma, 0, 0}, v0{0, 0, 0}, v1{0, 0, 0};
  const float dt = 1e-4f;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 f = seed_lj_force(P, x1 - x0);
    v1 = (1 - damping) * v1 + (dt / m) * f;
    v0 = (1 - damping) * v0 - (dt / m) * f;
    x1 += dt * v1;
    x0 += dt * v0;
  }
  EXPECT_NEAR(norm(x1 - x0), std::sqrt(2.0f) * P.sigma, 1e-3f * P.sigma);
}

TEST(Rosensweig, ScalesOfATypicalFerrofluid) {
  // rho = 1200 kg/m^3, sigma = 0.03 N/m, g = 9.81: lambda_c = 10.0 mm, the ~1 cm spike spacing
  // seen in experiments (Cowley & Rosensweig 1967 report 1.1 cm for their fluid); chi = 1.5.
  const double chi = 1.5, rho = 1200, g = 9.81, sigma = 0.03, mu0 = 4e-7 * M_PI;
  const Rosensweig r = rosensweig(chi, rho, g, sigma);
  EXPECT_NEAR(r.wavelength, 0.01003, 1e-4);
  EXPECT_NEAR(r.critical_magnetization, 6470, 20);
  // Independent of the closed forms: the flat deep layer's dispersion relation (Rosensweig,
  // Ferrohydrodynamics, Eq. 7.29, linear law, r0 = 1 + chi),
  //   rho w^2 = rho g k + sigma k^3 - mu0 r0/(1 + r0) M^2 k^2,
  // scanned over k: stable for every k just below M_c, unstable just above, and the first
  // wavenumber to go unstable is 2 pi / lambda_c.
  const double r0 = 1 + chi;
  auto w2 = [&](double M, double k) {
    return g * k + sigma / rho * k * k * k - mu0 * r0 / (1 + r0) * M * M * k * k / rho;
  };
  double min_below = INFINITY, min_above = INFINITY, k_first = 0;
  for (int i = 1; i <= 20000; ++i) {
    const double k = i * 0.1;  // 0.1 to 2000 1/m
    min_below = std::min(min_below, w2(0.999 * r.critical_magnetization, k));
    const double a = w2(1.001 * r.critical_magnetization, k) / k;
    if (a < min_above) min_above = a, k_first = k;
  }
  EXPECT_GT(min_below, 0);
  EXPECT_LT(min_above, 0);
  EXPECT_NEAR(k_first, 2 * M_PI / r.wavelength, 0.01 * 2 * M_PI / r.wavelength);
  // The hexagonal spacing from the pattern itself: three waves of |k| = k_c at 120 degrees,
  // sum cos(k_i . x); the nearest maximum to the one at the origin.
  const double kc = 2 * M_PI / r.wavelength, L = 1.5 * r.wavelength;
  double nearest = INFINITY;
  for (int a = 0; a <= 600; ++a)
    for (int b = 0; b <= 600; ++b) {
      const double x = -L + a * 2 * L / 600, y = -L + b * 2 * L / 600;
      double f = 0;
      for (int i = 0; i < 3; ++i)
        f += std::cos(kc * (x * std::cos(2 * M_PI * i / 3) + y * std::sin(2 * M_PI * i / 3)));
      const double d = std::hypot(x, y);
      if (f > 2.999 && d > 0.5 * r.wavelength) nearest = std::min(nearest, d);
    }
  std::printf(
      "dispersion: first unstable k %.1f 1/m (2 pi / lambda_c %.1f); pattern spacing "
      "%.3f mm (r.spacing %.3f mm)\n",
      k_first, kc, 1e3 * nearest, 1e3 * r.spacing);
  EXPECT_NEAR(nearest, r.spacing, 0.01 * r.spacing);
}

// Against published values, Gollwitzer, Matthies, Richter, Rehberg & Tobiska 2007 (J. Fluid
// Mech. 571, 455), fluid APG512a: rho 1236 kg/m^3, sigma 30.57 mN/m, chi0 1.172, Ms 14.59 kA/m
// (Langevin). Their linear theory for this law gives the onset at B_c = 17.2 mT, and
// k_c = sqrt(rho g / sigma) = 629.8 1/m (lambda_c = 9.98 mm, hexagonal spacing 11.5 mm).
TEST(Rosensweig, LangevinOnsetMatchesGollwitzer2007) {
  const Rosensweig r = rosensweig(1.172, 1236, 9.81, 0.03057, 14590);
  const double mu0 = 4e-7 * M_PI;
  const double Bc = mu0 * (r.critical_field + r.critical_magnetization);  // flat layer: B = mu0 H0
  EXPECT_NEAR(Bc, 17.2e-3, 0.1e-3);
  EXPECT_NEAR(2 * M_PI / r.wavelength, 629.8, 1.0);
  EXPECT_NEAR(r.spacing, 11.5e-3, 0.05e-3);
  // The linear form of the same fluid's initial susceptibility is 2.5% low in M_c: the chord
  // and tangent permeabilities of the Langevin law are lower than 1 + chi0 at the onset.
  const Rosensweig lin = rosensweig(1.172, 1236, 9.81, 0.03057);
  EXPECT_NEAR(lin.critical_magnetization / r.critical_magnetization, 0.975, 0.003);
}
