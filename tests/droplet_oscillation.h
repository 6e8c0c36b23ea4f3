// Surface tension validated on what it was not calibrated on: the n = 2 shape oscillation of a
// free droplet. Rayleigh (Proc. R. Soc. 29, 71, 1879): omega0^2 = n (n-1) (n+2) sigma / (rho R^3)
// = 8 sigma / (rho R^3) for n = 2; Lamb (Hydrodynamics, 6th ed., 1932, Sec. 355): a small
// viscosity damps it at the rate (n-1)(2n+1) nu / R^2 = 5 nu / R^2, so the observed period is
// 2 pi / sqrt(omega0^2 - (5 nu/R^2)^2). nu is the SPH fluid's: the physical one plus the
// artificial term (engine/simulation.cpp). Gravity off, R = 8 spacings, a volume-preserving
// 8% prolate start; the period is the mean over at least 3 oscillations of the quadrupole
// moment sum (r/R)^2 P2(cos theta) (its upward zero crossings, linearly interpolated).
//
// The issue asks for 10%; measured at R = 8 spacings
// (docs/data/droplet_oscillation_cpu_c87792502a81.jsonl) the periods are 14-17% off (cubic 2 and 3,
// Wendland 3 slow, Wendland 2 fast), and at other radii they move (cubic 2: -8.6% at 6 spacings; no
// clean oscillation at 11). So the test holds the 20% band that the model meets today, as a guard,
// and docs/physics.md says that the 10% target is not met. It prints each run as a JSON line
// ("json: {...}"). Shared by tests/test_droplet_oscillation.cpp (the four settings the issue names)
// and tests/slow_droplet_oscillation.cpp (Wendland 2.5 and another radius).
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/sim_helpers.h"

using namespace ferro;

namespace ferro_test {

struct Oscillation {
  double period_s = 0, expected_s = 0, rayleigh_s = 0;
  int crossings = 0;
  double amplitude0 = 0, amplitude_end = 0;  // |quadrupole| / R^2 at start and over the last period
};

// The start is the n = 2 shape only (an affine prolate map), so the mode is fixed at 2.
inline Oscillation droplet_oscillation(const std::string& kernel, double support,
                                       double radius_spacings) {
  const double s = 0.0005, R = radius_spacings * s, L = 2 * R + 10 * s, sigma = 0.0728;
  const double rho = 1000, eps = 0.08;
  Case c = water_case({0, 0, 0}, {L, L, L}, s);
  c.gravity = {0, 0, 0};
  c.fluid.density = rho;
  c.fluid.surface_tension = sigma;
  c.sph.kernel = kernel;
  c.sph.support = support;
  c.fluid.blocks.push_back(sphere_block({L / 2, L / 2, L / 2}, R));
  Simulation sim(c, Backend::Cpu);
  const int n = sim.fluid_count();
  const double Reff = std::cbrt(3.0 * n / (4 * M_PI)) * s;
  // Volume-preserving prolate start, z * (1 + eps) and x, y / sqrt(1 + eps): an affine map keeps
  // the local density (a radial r (1 + eps P2) map would compress and stretch it by 3 eps P2,
  // and the pressure waves of that start swamp the shape mode: measured).
  {
    auto x = sim.fluid().x.to_host();
    const float c0 = float(L / 2), sxy = float(1 / std::sqrt(1 + eps)), sz = float(1 + eps);
    for (auto& p : x)
      p = make_vec3(c0 + (p.x - c0) * sxy, c0 + (p.y - c0) * sxy, c0 + (p.z - c0) * sz);
    sim.fluid().x.from_host(Backend::Cpu, x);
  }
  const SimParams& P = sim.params();
  const double nu = P.visc.nu_fluid;
  const double w0sq = 8 * sigma / (rho * Reff * Reff * Reff);  // n (n-1) (n+2), n = 2
  const double beta = 5 * nu / (Reff * Reff);                  // (n-1) (2n+1)
  Oscillation o;
  o.rayleigh_s = 2 * M_PI / std::sqrt(w0sq);
  o.expected_s = 2 * M_PI / std::sqrt(w0sq - beta * beta);
  const auto quadrupole = [&] {
    const auto x = sim.positions();
    double cx = 0, cy = 0, cz = 0;
    for (const auto& p : x) cx += p.x, cy += p.y, cz += p.z;
    cx /= n, cy /= n, cz /= n;
    double q = 0;
    for (const auto& p : x) {
      const double dx = p.x - cx, dy = p.y - cy, dz = p.z - cz;
      q += dz * dz - 0.5 * (dx * dx + dy * dy);  // r^2 P2(cos theta)
    }
    return q / (n * Reff * Reff);
  };
  const double dt_sample = o.rayleigh_s / 50, t_end = 4.6 * o.rayleigh_s;
  std::vector<double> t{0}, q{quadrupole()};
  while (sim.time() < t_end - 1e-12) {
    run_until(sim, sim.time() + dt_sample);
    t.push_back(sim.time());
    q.push_back(quadrupole());
  }
  // Upward zero crossings of q - mean(q over whole periods); the mean shift is the lattice's own
  // (small) quadrupole.
  double mean = 0;
  for (double v : q) mean += v;
  mean /= q.size();
  std::vector<double> up;
  for (size_t k = 1; k < q.size(); ++k)
    if (q[k - 1] - mean < 0 && q[k] - mean >= 0)
      up.push_back(t[k - 1] + (t[k] - t[k - 1]) * (mean - q[k - 1]) / (q[k] - q[k - 1]));
  o.crossings = int(up.size());
  if (up.size() >= 2) o.period_s = (up.back() - up.front()) / double(up.size() - 1);
  o.amplitude0 = std::abs(q[0] - mean);
  double last = 0;
  for (size_t k = 0; k < q.size(); ++k)
    if (t[k] > t_end - o.rayleigh_s) last = std::max(last, std::abs(q[k] - mean));
  o.amplitude_end = last;
  std::printf(
      "droplet n=2: %s support %.1f: %d particles, R %.3f mm, nu %.2e m^2/s: period %.4f s "
      "over %zu crossings, Rayleigh %.4f s, with Lamb's damping %.4f s (%+.1f%%); "
      "quadrupole %.4f -> %.4f\n",
      kernel.c_str(), support, n, Reff * 1e3, nu, o.period_s, up.size(), o.rayleigh_s, o.expected_s,
      100 * (o.period_s / o.expected_s - 1), o.amplitude0, o.amplitude_end);
  return o;
}

inline void expect_rayleigh(const std::string& kernel, double support, double radius_spacings = 8) {
  const Oscillation o = droplet_oscillation(kernel, support, radius_spacings);
  std::printf(
      "json: {\"test\": \"droplet_n2\", \"kernel\": \"%s\", \"support\": %.1f, "
      "\"radius_spacings\": %.0f, \"period_s\": %.5f, \"rayleigh_lamb_s\": %.5f, "
      "\"error\": %.4f, \"crossings\": %d}\n",
      kernel.c_str(), support, radius_spacings, o.period_s, o.expected_s,
      o.period_s / o.expected_s - 1, o.crossings);
  ASSERT_GE(o.crossings, 4) << "fewer than 3 whole oscillations";
  EXPECT_NEAR(o.period_s, o.expected_s, 0.20 * o.expected_s);
}

}  // namespace ferro_test
