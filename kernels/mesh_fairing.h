// Mesh fairing without shrinkage: Taubin 1995, "A signal processing approach to fair surface
// design" (SIGGRAPH '95), the lambda|mu filter. Each iteration moves every vertex by lambda
// times its umbrella Laplacian (the mean of its edge neighbours minus itself), then by mu < 0
// times the new one: a low-pass filter whose pass band k_PB = 1/lambda + 1/mu keeps shapes
// longer than a few edges while it removes the particle-scale ripple (terraces) of a
// reconstructed surface; plain Laplacian smoothing (mu = 0) shrinks the surface instead.
// lambda = 0.5, mu = -0.53 (k_PB = 0.11, the paper's example values).
#pragma once
#include <cstdint>

#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

struct FairingParams {
  float lambda = 0.5f;
  float mu = -0.53f;
};

// x[i] + f (mean of x over i's neighbours nbr[start[i] .. start[i + 1]) - x[i]).
FERRO_HD inline Vec3 umbrella_step(int i, const int32_t* start, const int32_t* nbr, const Vec3* x,
                                   float f) {
  const int a = start[i], b = start[i + 1];
  const Vec3 xi = x[i];
  if (b <= a) return xi;
  Vec3 c{0, 0, 0};
  for (int k = a; k < b; ++k) c += x[nbr[k]];
  return xi + f * ((1.0f / float(b - a)) * c - xi);
}

}  // namespace ferro
