// SPH smoothing kernels in 3D with compact support radius H (W = 0 for r >= H).
//  - cubic: Monaghan's M4 cubic spline, written with support H (sigma = 8/(pi H^3)).
//  - wendland: Wendland C2 (Dehnen & Aly 2012 normalisation, sigma = 21/(2 pi H^3)).
#pragma once
#include <cmath>

#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

enum class KernelType : int { Cubic = 0, Wendland = 1 };

struct SphKernel {
  KernelType type = KernelType::Cubic;
  float H = 1;      // support radius, m
  float inv_H = 1;  // 1/H
  float sigma = 0;  // normalisation / H^3
  float W0 = 0;     // W(0)

  static SphKernel make(KernelType t, float support) {
    SphKernel k;
    k.type = t;
    k.H = support;
    k.inv_H = 1.0f / support;
    const float pi = 3.14159265358979f;
    const float h3 = support * support * support;
    k.sigma = (t == KernelType::Cubic) ? 8.0f / (pi * h3) : 21.0f / (2.0f * pi * h3);
    k.W0 = k.W(0.0f);
    return k;
  }

  // W(r), 1/m^3.
  FERRO_HD float W(float r) const {
    const float q = r * inv_H;
    if (q >= 1.0f) return 0.0f;
    if (type == KernelType::Cubic) {
      if (q <= 0.5f) return sigma * (6.0f * q * q * (q - 1.0f) + 1.0f);
      const float t = 1.0f - q;
      return sigma * 2.0f * t * t * t;
    }
    const float t = 1.0f - q;
    return sigma * t * t * t * t * (1.0f + 4.0f * q);
  }

  // W at q = r / H of a kernel of type T, for row loops that must vectorize (the surface splat,
  // engine/surface.cpp): no branch on q (the cubic's pieces by select, t = max(1 - q, 0) so it
  // is 0 at q >= 1) and the type fixed at compile time. The same operations in the same order
  // as W, so the same values for q < 1 (tests/test_kernels.cpp checks it bit for bit); W keeps
  // its branches for the per-neighbour loops.
  template <KernelType T>
  FERRO_HD float W_q(float q) const {
    const float u = 1.0f - q, t = u > 0.0f ? u : 0.0f;
    if (T == KernelType::Cubic) {
      const float inner = sigma * (6.0f * q * q * (q - 1.0f) + 1.0f);
      const float outer = sigma * 2.0f * t * t * t;
      return q <= 0.5f ? inner : outer;
    }
    return sigma * t * t * t * t * (1.0f + 4.0f * q);
  }

  // dW/dr divided by r (so grad W = d * dWdr_over_r), 1/m^5. Finite at r -> 0.
  FERRO_HD float dWdr_over_r(float r) const {
    const float q = r * inv_H;
    if (q >= 1.0f) return 0.0f;
    const float s = sigma * inv_H * inv_H;  // sigma / H^2 (dq/dr = 1/H, divided by r = q H)
    if (type == KernelType::Cubic) {
      if (q <= 0.5f) return s * (18.0f * q - 12.0f);  // f'(q)/q with f = 6q^3-6q^2+1
      const float t = 1.0f - q;
      return q > 0.0f ? s * (-6.0f * t * t) / q : 0.0f;
    }
    const float t = 1.0f - q;
    return s * (-20.0f * t * t * t);  // f'(q)/q with f = (1-q)^4 (1+4q)
  }

  // grad_i W(x_i - x_j) given d = x_i - x_j and |d| = r.
  FERRO_HD Vec3 gradW(Vec3 d, float r) const { return dWdr_over_r(r) * d; }
};

// Host only: the sum of W over a simple cubic lattice of spacing s around one site (the site
// included), or over its layers k >= k_min only. An undisturbed lattice has mass * this as its
// density (engine/simulation.cpp sets the mass from it; io/case_start_density.cpp compares).
inline double lattice_kernel_sum(const SphKernel& K, double s, int k_min = -(1 << 30)) {
  const int m = static_cast<int>(K.H / s) + 2;
  double sum = 0;
  for (int k = (k_min > -m ? k_min : -m); k <= m; ++k)
    for (int j = -m; j <= m; ++j)
      for (int i = -m; i <= m; ++i)
        sum += K.W(static_cast<float>(s * std::sqrt(double(i * i + j * j + k * k))));
  return sum;
}

}  // namespace ferro
