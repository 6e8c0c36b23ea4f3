// Magnetization law of the fluid: linear M = chi H, or Langevin's law of a colloid of
// single-domain particles, M = Ms L(3 chi H / Ms), L(x) = coth x - 1/x (Rosensweig,
// Ferrohydrodynamics, 1985, Eq. 2.38), whose slope at H = 0 is chi.
#pragma once
#include "kernels/hd.h"

namespace ferro {

struct MagnetizationLaw {
  float chi = 1;  // initial susceptibility (dimensionless)
  float Ms = 0;   // A/m; 0 = linear
};

// Secant susceptibility M(H)/H at field magnitude h (A/m): chi for the linear law, falling
// toward Ms/h as the Langevin law saturates.
FERRO_HD inline float secant_susceptibility(const MagnetizationLaw& law, float h) {
  if (law.Ms <= 0.0f) return law.chi;
  const float x = 3.0f * law.chi * h / law.Ms;
  if (x < 1e-2f) return law.chi * (1.0f - x * x / 15.0f);  // 3 L(x)/x = 1 - x^2/15 + O(x^4)
  return 3.0f * law.chi * (1.0f / tanhf(x) - 1.0f / x) / x;
}

}  // namespace ferro
