// Tait equation of state, Becker & Teschner 2007 (WCSPH), gamma = 7.
// p = B ((rho/rho0)^7 - 1), B = rho0 c^2 / 7, clamped at p >= p_floor. With summed densities
// p_floor = 0: a free surface's deficient densities would otherwise read as tension and pull the
// surface into clumps (tensile instability); cohesion comes from the surface-tension term. With
// the continuity density (kernels/density_continuity.h) p_floor is -p_a, the ambient pressure: the
// liquid carries a tension down to -p_a, where its absolute pressure reaches 0 (cavitation).
#pragma once
#include "kernels/hd.h"

namespace ferro {

struct TaitParams {
  float rho0 = 1000;  // kg/m^3
  float B = 0;        // Pa
  float p_floor = 0;  // Pa, <= 0: the most negative pressure (0 with summed densities)
};

FERRO_HD inline float tait_pressure(float rho, TaitParams p) {
  const float r = rho / p.rho0;
  const float r2 = r * r;
  const float r7 = r2 * r2 * r2 * r;
  const float pr = p.B * (r7 - 1.0f);
  return pr > p.p_floor ? pr : p.p_floor;
}

}  // namespace ferro
