// The magnetic traction's response to a surface ripple against the linear theory: the check that
// the traction route can make the normal-field instability at the right field (issue 17).
// Cowley & Rosensweig 1967 (Rosensweig, Ferrohydrodynamics, 1985, Sec. 7.1): a flat layer in a
// normal field whose surface is rippled by zeta cos(k x) sees its normal traction T change by
//   dT = mu0 M^2 k zeta / (1 + 1 / r0),  r0 = sqrt(mu_c mu_t) / mu0
// (chord and tangent permeabilities 1 + M/H, 1 + dM/dH at the layer's H); that term against
// rho g + sigma k^2 is what sets the onset, so dT / theory is the fraction of the magnetic
// destabilisation the discretisation keeps, and the onset field scales as its -1/2 power.
// Setup: cases/rosensweig_apg512a.toml at a given spacing (B = 18.87 mT, eps = 0.2, held), the
// layer's particles displaced by zeta cos(k (x - 40 mm)) z / top at k = kc, one step, and
// T = a + b cos + c sin fitted over the surface particles (within 0.6 spacings of the displaced
// top) 20 mm or more from the walls; M (and H for r0) from the particles in the lower third there
// (a finite 80 mm plate: its bulk M is a few percent above an infinite layer's, and the theory
// takes the plate's own). Shared by tests/test_traction_ripple.cpp and tests/traction_ripple.cpp
// (the measurement behind docs/data/traction_ripple_*.jsonl).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/simulation.h"
#include "io/case.h"

namespace ferro_test {
using namespace ferro;

struct RippleResponse {
  double spacing = 0, zeta = 0, depth = 0;  // m
  int particles = 0, fitted = 0;
  double T0 = 0, dT = 0;        // Pa: mean and cos amplitude of T over the surface
  double M = 0, H = 0, r0 = 0;  // A/m, A/m, -: the plate's bulk
  double theory = 0;            // Pa: mu0 M^2 k zeta / (1 + 1/r0)
  double ratio() const { return dT / theory; }
};

inline RippleResponse traction_ripple_response(double spacing, double zeta, double depth) {
  RippleResponse r;
  r.spacing = spacing, r.zeta = zeta, r.depth = depth;
  char blk[96];
  std::snprintf(blk, sizeof blk, "fluid.block[0].max=[0.08,0.08,%.6g]", depth);
  char sp[64];
  std::snprintf(sp, sizeof sp, "fluid.spacing=%.6g", spacing);
  const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/rosensweig_apg512a.toml",
                           {sp, blk, "magnet[0].key[0].field=[0,0,15014]"});
  Simulation sim(c, Backend::Cpu);
  r.particles = sim.fluid_count();
  const double k = std::sqrt(c.fluid.density * 9.81 / c.fluid.surface_tension);
  std::vector<Vec3> x = sim.fluid().x.to_host();
  float top = 0;
  for (const Vec3& p : x) top = std::max(top, p.z);
  for (Vec3& p : x) p.z += float(zeta * std::cos(k * (p.x - 0.04)) * (p.z / top));
  sim.fluid().x.from_host(Backend::Cpu, x);
  sim.step(1.0);
  const std::vector<float> T = sim.magnetics()->traction.to_host();
  const std::vector<Vec3> m = sim.magnetics()->m.to_host(), H = sim.magnetics()->H.to_host();
  const std::vector<Vec3> y = sim.fluid().x.to_host();  // the same (sorted) order as T and m
  const double V = double(sim.params().mass) / sim.params().rho0;
  double S[3][4] = {{0}};
  double msum = 0, hsum = 0;
  int nm = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    const Vec3 p = y[i];
    if (p.x < 0.02 || p.x > 0.06 || p.y < 0.02 || p.y > 0.06) continue;
    const double phase = k * (p.x - 0.04);
    if (p.z < top / 3) msum += m[i].z / V, hsum += H[i].z, ++nm;
    if (p.z < top + zeta * std::cos(phase) - 0.6 * spacing) continue;
    const double f[3] = {1, std::cos(phase), std::sin(phase)};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) S[a][b] += f[a] * f[b];
      S[a][3] += f[a] * T[i];
    }
    ++r.fitted;
  }
  for (int a = 0; a < 3; ++a)  // Gaussian elimination of the 3 x 3 normal equations
    for (int q = a + 1; q < 3; ++q) {
      const double f = S[q][a] / S[a][a];
      for (int b = 0; b < 4; ++b) S[q][b] -= f * S[a][b];
    }
  double sol[3];
  for (int a = 2; a >= 0; --a) {
    double v = S[a][3];
    for (int b = a + 1; b < 3; ++b) v -= S[a][b] * sol[b];
    sol[a] = v / S[a][a];
  }
  r.T0 = sol[0], r.dT = sol[1];
  r.M = msum / std::max(1, nm), r.H = hsum / std::max(1, nm);
  // The Langevin law's chord and tangent at the plate's H (double precision).
  const double chi = c.magnetics.susceptibility, Ms = c.magnetics.saturation;
  const double xi = 3 * chi * r.H / Ms;
  const double L = 1 / std::tanh(xi) - 1 / xi, dL = 1 / (xi * xi) - 1 / std::pow(std::sinh(xi), 2);
  r.r0 = std::sqrt((1 + Ms * L / r.H) * (1 + 3 * chi * dL));
  const double mu0 = 4e-7 * 3.14159265358979;
  r.theory = mu0 * r.M * r.M * k * zeta / (1 + 1 / r.r0);
  return r;
}

inline std::string ripple_json(const RippleResponse& r) {
  char b[512];
  std::snprintf(b, sizeof b,
                "{\"spacing_m\": %.6g, \"spacings_per_lambda_c\": %.3g, \"zeta_m\": %.4g, "
                "\"depth_m\": %.4g, \"particles\": %d, \"fitted\": %d, \"T0_Pa\": %.5g, "
                "\"dT_Pa\": %.5g, \"bulk_M_A_m\": %.5g, \"bulk_H_A_m\": %.5g, \"r0\": %.4g, "
                "\"theory_dT_Pa\": %.5g, \"ratio\": %.4g}",
                r.spacing, 2 * 3.14159265358979 / std::sqrt(1236 * 9.81 / 0.03057) / r.spacing,
                r.zeta, r.depth, r.particles, r.fitted, r.T0, r.dT, r.M, r.H, r.r0, r.theory,
                r.ratio());
  return b;
}

}  // namespace ferro_test
