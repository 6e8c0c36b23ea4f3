// CALIBRATION CHECK, not a validation: the factor 3.72 in surface_tension_gamma()
// (engine/simulation.cpp) was fitted on these very droplets, so this test only checks that the
// engine still reproduces its own calibration. The validation is the n = 2 droplet oscillation
// (tests/test_droplet_oscillation.cpp). At supports 2.5 and 3 this Laplace fit does not work at
// all (the fitted slope is negative or 75% low at 5-10 spacings: measured, docs/physics.md).
//
// Surface tension (Akinci et al. 2013 model, gamma derived from sigma) against the
// Young-Laplace law: a droplet without gravity has an inner pressure jump 2 sigma / R.
// In a particle model the cohesion also compresses the bulk by a constant internal pressure
// P0 (the virial of the pair force, the same for every radius, ~90 Pa for water at 1 mm
// spacing), so the test fits p_in = P0 + 2 sigma_eff / R over four radii (5 to 10 spacings)
// and checks sigma_eff against sigma within 20%, P0 against the analytic bulk value within
// 25%, and each droplet's pressure against P0 + 2 sigma/R within 10%. Measured: sigma_eff
// 0.0759 and 0.0827 N/m for 0.0728 (+4%, +14%) on two builds that differ only in the float
// rounding of the spline's constant, so the fit itself scatters by about 10%; P0 83-85 Pa for
// 80.5 Pa analytic. Single droplets scatter by up to 9 Pa about the fit (WCSPH pressure noise
// and the lattice shape of small spheres), which is why the jump is fitted over four radii.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
struct DropResult {
  double R, p_in;
};

DropResult droplet_pressure(double radius_spacings, double sigma) {
  const double s = 0.001, R = radius_spacings * s, L = 2 * R + 8 * s;
  Case c = water_case({0, 0, 0}, {L, L, L}, s);
  c.gravity = {0, 0, 0};
  c.fluid.surface_tension = sigma;
  c.sph.artificial_viscosity = 0.3;  // damp the capillary oscillation within the run
  c.sph.speed_of_sound = 5.0;        // one EOS for every radius (density error < 0.1%)
  c.fluid.blocks.push_back(sphere_block({L / 2, L / 2, L / 2}, R));
  Simulation sim(c, Backend::Cpu);
  const int n = sim.fluid_count();
  const double Reff = std::cbrt(3.0 * n / (4 * M_PI)) * s;
  const Vec3 centre = make_vec3(float(L / 2), float(L / 2), float(L / 2));
  // Time-average the mean pressure of the inner half radius over the settled part.
  double sum = 0;
  int samples = 0;
  for (int k = 0; k <= 12; ++k) {
    run_until(sim, 0.08 + 0.01 * k);
    const auto x = sim.positions();
    const auto p = sim.pressures();
    double sp = 0;
    int m = 0;
    for (int i = 0; i < n; ++i)
      if (norm(x[i] - centre) < 0.5 * Reff) {
        sp += p[i];
        ++m;
      }
    EXPECT_GT(m, 10);
    sum += sp / m;
    ++samples;
  }
  return {Reff, sum / samples};
}
}  // namespace

TEST(Droplet, LaplacePressureMatchesTwoSigmaOverR) {
  const double sigma = 0.0728;  // water, N/m
  std::vector<DropResult> r;
  for (double k : {5.0, 6.5, 8.0, 10.0}) r.push_back(droplet_pressure(k, sigma));
  // Least squares p = P0 + B / R.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& d : r) {
    const double x = 1 / d.R;
    sx += x;
    sy += d.p_in;
    sxx += x * x;
    sxy += x * d.p_in;
  }
  const double n = double(r.size());
  const double B = (n * sxy - sx * sy) / (n * sxx - sx * sx), P0 = (sy - B * sx) / n;
  const double sigma_eff = B / 2;
  Case c = water_case({0, 0, 0}, {1, 1, 1}, 0.001);
  c.fluid.surface_tension = sigma;
  const SimParams P = derive_params(c);
  const double Pint = cohesion_internal_pressure(P.st.gamma, P.rho0, P.kernel.H);
  for (const auto& d : r)
    std::printf("  R %.4f m  p_in %.2f Pa  (P0 + 2 sigma/R = %.2f Pa)\n", d.R, d.p_in,
                P0 + 2 * sigma / d.R);
  std::printf("droplet: sigma_eff %.4f N/m (sigma %.4f), P0 %.1f Pa (analytic bulk %.1f Pa)\n",
              sigma_eff, sigma, P0, Pint);
  EXPECT_NEAR(sigma_eff, sigma, 0.20 * sigma);
  EXPECT_NEAR(P0, Pint, 0.25 * Pint);
  for (const auto& d : r) EXPECT_NEAR(d.p_in, P0 + 2 * sigma / d.R, 0.10 * d.p_in);
}
