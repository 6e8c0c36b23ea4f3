// Seed physics for spikes (paper Sec. 3.1; issue 5 builds the seeds on it): the Lennard-Jones
// repulsion between seeds (Eq. 1-2) and the Rosensweig instability scales that set how many
// seeds a surface carries.
//
// Eq. 1 as printed, U = 4 eps [(s/d)^p - (s/d)^q] with p = 2 < q = 4, is attractive without
// bound at short range (the negative q term wins): seeds would collapse. We read it with the
// higher, repulsive power positive, U = 4 eps [(s/d)^q - (s/d)^p]: repulsive up close, weakly
// attractive beyond its minimum at d = (q/p)^(1/(q-p)) s = sqrt(2) s (p = 2, q = 4), depth eps.
#pragma once
#include <cmath>

#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

struct SeedLJ {
  float eps = 1e-6f;     // J, depth of the well
  float sigma = 1e-3f;   // m; the equilibrium spacing is sqrt(2) sigma
  float cutoff = 3e-3f;  // m, beyond this the pair adds nothing
};

// U(d) (J), p = 2, q = 4.
FERRO_HD inline float seed_lj_potential(const SeedLJ& P, float d) {
  const float s2 = P.sigma * P.sigma / (d * d);
  return 4.0f * P.eps * (s2 * s2 - s2);
}

// Force (N) on seed i from seed j at offset d = x_i - x_j: -dU/dr along d, so positive
// (outward) up close. Zero beyond the cutoff and for coincident seeds. Below sigma/2 the
// magnitude is held at its value there (56x the force at sigma): a soft core, so two seeds
// that meet (a surface folding over) part without a 1/d^5 kick.
FERRO_HD inline Vec3 seed_lj_force(const SeedLJ& P, Vec3 d) {
  const float r2 = norm2(d);
  if (r2 >= P.cutoff * P.cutoff || r2 <= 0.0f) return Vec3{0, 0, 0};
  const float rc2 = 0.25f * P.sigma * P.sigma;
  const float q2 = r2 > rc2 ? r2 : rc2;
  const float s2 = P.sigma * P.sigma / q2;
  // |F| = -dU/dr = (4 eps / r)(4 s2^2 - 2 s2), at max(r, sigma/2)
  const float f = 4.0f * P.eps * (4.0f * s2 * s2 - 2.0f * s2) / sqrtf(q2);
  return (f / sqrtf(r2)) * d;
}

// Rosensweig instability of a flat ferrofluid layer in a normal field (Cowley & Rosensweig
// 1967; Rosensweig, Ferrohydrodynamics, Sec. 7.1): spikes appear once the magnetization
// exceeds M_c with mu0 M_c^2 = 2 (1 + 1/r0) sqrt(rho g sigma), r0 = sqrt(mu_c mu_t) / mu0 from
// the chord and tangent permeabilities 1 + M/H and 1 + dM/dH at the critical state (Rosensweig
// Eq. 7.33; linear law: r0 = 1 + chi, so 2 (2 + chi)/(1 + chi)), at the capillary wavelength
// lambda_c = 2 pi sqrt(sigma / (rho g)), on a hexagonal pattern of spacing a = 2 lambda_c / sqrt3.
// With Langevin's law (Ms > 0) M_c is found by fixed-point iteration; for APG512a (Gollwitzer et
// al. 2007: chi0 1.172, Ms 14.59 kA/m) it gives B_c = mu0 (H + M_c) = 17.22 mT, their theory's
// 17.2 mT, where the linear form would be 2.5% low in M_c.
struct Rosensweig {
  double critical_magnetization;  // A/m
  double wavelength;              // m
  double spacing;                 // m, hexagonal nearest-neighbour distance
  double critical_field;          // A/m, the field inside the flat layer at onset
};
// The capillary (critical) wavelength 2 pi sqrt(sigma / (rho g)), m: the one place ferro computes
// it (the wall margin of the traction, the physical mode's finder and its loader check).
inline double critical_wavelength(double sigma_surface, double rho, double g) {
  return 2.0 * 3.14159265358979 * std::sqrt(sigma_surface / (rho * g));
}
inline Rosensweig rosensweig(double chi, double rho, double g, double sigma_surface,
                             double Ms = 0) {
  const double mu0 = 4e-7 * 3.14159265358979;
  const double cap = std::sqrt(rho * g * sigma_surface);
  double M = std::sqrt(2.0 * (2.0 + chi) / (1.0 + chi) * cap / mu0), H = M / chi;
  if (Ms > 0) {
    const auto L = [](double x) { return x < 1e-4 ? x / 3 : 1 / std::tanh(x) - 1 / x; };
    const auto dL = [](double x) {
      return x < 1e-4 ? 1.0 / 3 : 1 / (x * x) - 1 / (std::sinh(x) * std::sinh(x));
    };
    for (int it = 0; it < 100; ++it) {
      if (M >= Ms) break;                  // no onset below saturation: keep the last estimate
      double lo = 0, hi = 1e3 * Ms / chi;  // H with Ms L(3 chi H / Ms) = M, by bisection
      for (int k = 0; k < 200; ++k) {
        const double h = 0.5 * (lo + hi);
        (Ms * L(3 * chi * h / Ms) < M ? lo : hi) = h;
      }
      H = 0.5 * (lo + hi);
      const double r0 = std::sqrt((1 + M / H) * (1 + 3 * chi * dL(3 * chi * H / Ms)));
      const double next = std::sqrt(2.0 * (1.0 + 1.0 / r0) * cap / mu0);
      const bool done = std::abs(next - M) < 1e-10 * M;
      M = next;
      if (done) break;
    }
  }
  const double lambda = critical_wavelength(sigma_surface, rho, g);
  return {M, lambda, 2.0 * lambda / std::sqrt(3.0), H};
}

}  // namespace ferro
