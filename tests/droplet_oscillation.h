// Surface tension validated on what it was not calibrated on: the n = 2 shape oscillation of a
// free droplet. Rayleigh (Proc. R. Soc. 29, 71, 1879): omega0^2 = n (n-1) (n+2) sigma / (rho R^3)
// = 8 sigma / (rho R^3) for n = 2; Lamb (Hydrodynamics, 6th ed., 1932, Sec. 355): a small
// viscosity damps it at the rate (n-1)(2n+1) nu / R^2 = 5 nu / R^2, so the observed period is
// 2 pi / sqrt(omega0^2 - (5 nu/R^2)^2). nu is the SPH fluid's: the physical one plus the
// artificial term (engine/simulation.cpp). Gravity off, R = 8 spacings.
//
// Protocol (as Morris 2000 starts his drops: by a velocity field, not a displaced lattice):
// the round lattice drop first relaxes for one Rayleigh period with kinetic damping (velocities
// zeroed 40 times), so the oscillation does not ride on the lattice drop's own settling; then
// the n = 2 mode starts from its potential flow v = A (-x/2, -y/2, z) about the centre
// (divergence-free), A = 0.75 eps omega0, which deforms the drop by about eps = 8%. The
// quadrupole moment q = sum (r/R)^2 P2(cos theta) is sampled 50 times a Rayleigh period for
// 4.6 periods and fitted by least squares with q = c0 + c1 t + e^{-beta t} (a cos wt + b sin wt)
// (the drift terms take the slow set of the lattice); the period is 2 pi / w.
//
// An affine 8% prolate start of the lattice (the first version) loaded the lattice itself: its
// first swing took 0.6 of a period and the quadrupole fell 40x in 4.6 periods, so its
// zero-crossing periods moved by 30% with the viscosity and the speed of sound (measured;
// docs/physics.md). Shared by tests/test_droplet_oscillation.cpp (the four settings the issue
// names) and tests/droplet_sweep.cpp (the sweep program behind docs/data).
#pragma once
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/sim_helpers.h"

namespace ferro_test {
using namespace ferro;

struct DropletSetup {
  std::string kernel = "cubic";
  double support = 2;  // spacings
  double radius_spacings = 8;
  double sigma = 0.0728;  // N/m (water)
  std::string solver = "wcsph";
  double max_density_error = 0;  // 0: the case default
  // Pa, fluid.ambient_pressure (< 0: absent). With sigma = 0 the drop's only surface energy is
  // the one the ambient-pressure stage carries (docs/physics.md); the expected period is then
  // Rayleigh's for expected_sigma.
  double ambient_pressure = -1;
  double expected_sigma = 0;  // N/m, 0: sigma
};

struct Oscillation {
  double period_s = 0;      // fitted, 2 pi / w
  double expected_s = 0;    // Rayleigh with Lamb's damping
  double rayleigh_s = 0;    // Rayleigh, undamped
  double beta_fit = 0;      // fitted damping rate, 1/s
  double beta_lamb = 0;     // 5 nu / R^2, 1/s
  double fit_r2 = 0;        // 1 - residual / variance of q
  double amplitude = 0;     // fitted |q| amplitude at the start
  bool fit_inside = false;  // the best fit is not on the edge of the (w, beta) search
  int particles = 0;
  double nu = 0;  // m^2/s
};

// Least-squares fit of q(t) = c0 + c1 t/T + e^{-beta t}(a cos wt + b sin wt): the linear part
// solved for each (w, beta) on a grid, w in [0.5, 1.5] omega0, beta in [0, 0.6] omega0.
inline void fit_damped(const std::vector<double>& t, const std::vector<double>& q, double w0,
                       double T, Oscillation& o) {
  double best = 1e300, bw = 0, bb = 0, amp = 0;
  int biw = 0, bib = 0;
  const int nw = 400, nb = 60;
  for (int iw = 0; iw <= nw; ++iw)
    for (int ib = 0; ib <= nb; ++ib) {
      const double w = w0 * (0.5 + double(iw) / nw), b = w0 * 0.6 * ib / nb;
      double A[4][5] = {};
      for (size_t k = 0; k < q.size(); ++k) {
        const double e = std::exp(-b * t[k]);
        const double f[4] = {1, t[k] / T, e * std::cos(w * t[k]), e * std::sin(w * t[k])};
        for (int i = 0; i < 4; ++i) {
          for (int j = 0; j < 4; ++j) A[i][j] += f[i] * f[j];
          A[i][4] += f[i] * q[k];
        }
      }
      for (int i = 0; i < 4; ++i) {  // Gauss with partial pivoting on the 4x4 normal equations
        int pv = i;
        for (int j = i + 1; j < 4; ++j)
          if (std::abs(A[j][i]) > std::abs(A[pv][i])) pv = j;
        for (int j = 0; j < 5; ++j) std::swap(A[i][j], A[pv][j]);
        for (int j = i + 1; j < 4; ++j) {
          const double m = A[j][i] / A[i][i];
          for (int l = i; l < 5; ++l) A[j][l] -= m * A[i][l];
        }
      }
      double c[4];
      for (int i = 3; i >= 0; --i) {
        double acc = A[i][4];
        for (int j = i + 1; j < 4; ++j) acc -= A[i][j] * c[j];
        c[i] = acc / A[i][i];
      }
      double res = 0;
      for (size_t k = 0; k < q.size(); ++k) {
        const double e = std::exp(-b * t[k]);
        const double d = q[k] - (c[0] + c[1] * t[k] / T +
                                 e * (c[2] * std::cos(w * t[k]) + c[3] * std::sin(w * t[k])));
        res += d * d;
      }
      if (res < best) best = res, bw = w, bb = b, biw = iw, bib = ib, amp = std::hypot(c[2], c[3]);
    }
  double mean = 0, var = 0;
  for (double v : q) mean += v;
  mean /= double(q.size());
  for (double v : q) var += (v - mean) * (v - mean);
  o.period_s = 2 * M_PI / bw;
  o.beta_fit = bb;
  o.amplitude = amp;
  o.fit_r2 = 1 - best / var;
  o.fit_inside = biw > 0 && biw < nw && bib < nb;
}

inline Oscillation droplet_oscillation(const DropletSetup& d) {
  const double s = 0.0005, R = d.radius_spacings * s, L = 2 * R + 10 * s;
  const double rho = 1000, eps = 0.08;
  Case c = water_case({0, 0, 0}, {L, L, L}, s);
  c.gravity = {0, 0, 0};
  c.fluid.density = rho;
  c.fluid.surface_tension = d.sigma;
  c.fluid.ambient_pressure = d.ambient_pressure;
  c.sph.kernel = d.kernel;
  c.sph.support = d.support;
  c.sph.solver = d.solver;
  if (d.max_density_error > 0) c.sph.max_density_error = d.max_density_error;
  c.fluid.blocks.push_back(sphere_block({L / 2, L / 2, L / 2}, R));
  Simulation sim(c, Backend::Cpu);
  const int n = sim.fluid_count();
  const double Reff = std::cbrt(3.0 * n / (4 * M_PI)) * s;
  const SimParams& P = sim.params();
  Oscillation o;
  o.particles = n;
  o.nu = P.visc.nu_fluid;
  const double sigma = d.expected_sigma > 0 ? d.expected_sigma : d.sigma;
  const double w0sq = 8 * sigma / (rho * Reff * Reff * Reff);  // n (n-1) (n+2), n = 2
  o.beta_lamb = 5 * o.nu / (Reff * Reff);                      // (n-1) (2n+1)
  o.rayleigh_s = 2 * M_PI / std::sqrt(w0sq);
  o.expected_s = 2 * M_PI / std::sqrt(w0sq - o.beta_lamb * o.beta_lamb);
  // Positions and velocities are read and written in the buffers' own (sorted) order.
  const auto centre = [&](const std::vector<Vec3>& x) {
    double cx = 0, cy = 0, cz = 0;
    for (const auto& p : x) cx += p.x, cy += p.y, cz += p.z;
    return std::array<double, 3>{cx / n, cy / n, cz / n};
  };
  const auto quadrupole = [&] {
    const auto x = sim.fluid().x.to_host();
    const auto m = centre(x);
    double q = 0;
    for (const auto& p : x) {
      const double dx = p.x - m[0], dy = p.y - m[1], dz = p.z - m[2];
      q += dz * dz - 0.5 * (dx * dx + dy * dy);  // r^2 P2(cos theta)
    }
    return q / (n * Reff * Reff);
  };
  for (int k = 0; k < 40; ++k) {  // relax: one Rayleigh period of kinetic damping
    run_until(sim, sim.time() + o.rayleigh_s / 40);
    sim.fluid().v.from_host(Backend::Cpu, std::vector<Vec3>(n, make_vec3(0, 0, 0)));
  }
  {
    const auto x = sim.fluid().x.to_host();
    const auto m = centre(x);
    const double A = 0.75 * eps * std::sqrt(w0sq);
    std::vector<Vec3> v(n);
    for (int i = 0; i < n; ++i)
      v[i] = make_vec3(float(-0.5 * A * (x[i].x - m[0])), float(-0.5 * A * (x[i].y - m[1])),
                       float(A * (x[i].z - m[2])));
    sim.fluid().v.from_host(Backend::Cpu, v);
  }
  const double t0 = sim.time(), dt_sample = o.rayleigh_s / 50, t_end = t0 + 4.6 * o.rayleigh_s;
  std::vector<double> t{0}, q{quadrupole()};
  while (sim.time() < t_end - 1e-12) {
    run_until(sim, sim.time() + dt_sample);
    t.push_back(sim.time() - t0);
    q.push_back(quadrupole());
  }
  fit_damped(t, q, std::sqrt(w0sq), o.rayleigh_s, o);
  std::printf(
      "droplet n=2: %s support %.1f, %s: %d particles, R %.3f mm, nu %.2e m^2/s: period %.4f s "
      "(Rayleigh %.4f s, with Lamb's damping %.4f s: %+.1f%%); damping %.1f 1/s (Lamb %.1f); "
      "fit r2 %.3f, amplitude %.4f\n",
      d.kernel.c_str(), d.support, d.solver.c_str(), n, Reff * 1e3, o.nu, o.period_s, o.rayleigh_s,
      o.expected_s, 100 * (o.period_s / o.expected_s - 1), o.beta_fit, o.beta_lamb, o.fit_r2,
      o.amplitude);
  return o;
}

inline std::string oscillation_json(const DropletSetup& d, const Oscillation& o) {
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "{\"test\": \"droplet_n2\", \"kernel\": \"%s\", \"support\": %g, "
                "\"radius_spacings\": %.0f, \"sigma\": %.4f, \"solver\": \"%s\", "
                "\"max_density_error\": %g, \"ambient_pressure\": %g, \"expected_sigma\": %.5f, "
                "\"particles\": %d, \"period_s\": %.5f, "
                "\"rayleigh_lamb_s\": %.5f, \"error\": %.4f, \"damping_1_s\": %.2f, "
                "\"lamb_damping_1_s\": %.2f, \"fit_r2\": %.3f}",
                d.kernel.c_str(), d.support, d.radius_spacings, d.sigma, d.solver.c_str(),
                d.max_density_error, d.ambient_pressure,
                d.expected_sigma > 0 ? d.expected_sigma : d.sigma, o.particles, o.period_s,
                o.expected_s, o.period_s / o.expected_s - 1, o.beta_fit, o.beta_lamb, o.fit_r2);
  return buf;
}

}  // namespace ferro_test
