// Tait equation of state, Becker & Teschner 2007 (WCSPH), gamma = 7.
// p = B ((rho/rho0)^7 - 1), B = rho0 c^2 / 7. Negative pressures are clamped to zero: a free
// surface in WCSPH otherwise pulls particles into clumps (tensile instability); cohesion comes
// from the surface-tension term instead.
#pragma once
#include "kernels/hd.h"

namespace ferro {

struct TaitParams {
  float rho0 = 1000;  // kg/m^3
  float B = 0;        // Pa
};

FERRO_HD inline float tait_pressure(float rho, TaitParams p) {
  const float r = rho / p.rho0;
  const float r2 = r * r;
  const float r7 = r2 * r2 * r2 * r;
  const float pr = p.B * (r7 - 1.0f);
  return pr > 0.0f ? pr : 0.0f;
}

}  // namespace ferro
