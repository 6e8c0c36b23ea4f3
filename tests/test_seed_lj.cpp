// Seed interaction (paper Eq. 1-2, read with the repulsive power winning up close) and the
// Rosensweig scales that size the spike pattern.
#include <gtest/gtest.h>

#include <cmath>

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
  // rho = 1200 kg/m^3, sigma = 0.03 N/m, g = 9.81: lambda_c = 2 pi sqrt(sigma/(rho g)) = 10.0 mm,
  // the ~1 cm spike spacing seen in experiments (Cowley & Rosensweig 1967 report 1.1 cm for
  // their fluid); chi = 1.5: mu0 Mc^2 = 2.8 sqrt(rho g sigma) -> Mc = 6.47 kA/m.
  const Rosensweig r = rosensweig(1.5, 1200, 9.81, 0.03);
  EXPECT_NEAR(r.wavelength, 2 * M_PI * std::sqrt(0.03 / (1200 * 9.81)), 1e-12);
  EXPECT_NEAR(r.wavelength, 0.01003, 1e-4);
  EXPECT_NEAR(r.critical_magnetization, 6470, 20);
  EXPECT_NEAR(r.spacing, 2 * r.wavelength / std::sqrt(3.0), 1e-12);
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
