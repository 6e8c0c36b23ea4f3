// SPH kernel properties (Monaghan 1992; Dehnen & Aly 2012): unit integral, compact support,
// W and its gradient against the papers' closed forms, and the gradient's unit first moment.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "kernels/sph_kernel.h"

using namespace ferro;

class KernelTest : public ::testing::TestWithParam<KernelType> {};

namespace {
// int_0^H f(r) dr by the midpoint rule in double (20,000 intervals).
template <class F>
double radial_integral(double H, F f) {
  const int n = 20000;
  double s = 0;
  for (int i = 0; i < n; ++i) s += f((i + 0.5) * H / n) * (H / n);
  return s;
}
}  // namespace

TEST_P(KernelTest, IntegratesToOne) {
  const float H = 0.037f;
  const SphKernel K = SphKernel::make(GetParam(), H);
  // 4 pi int_0^H r^2 W(r) dr.
  EXPECT_NEAR(radial_integral(H, [&](double r) { return 4 * M_PI * r * r * K.W(float(r)); }), 1.0,
              1e-4);
}

TEST_P(KernelTest, LatticeSumApproximatesOne) {
  // Sum of W over a cubic lattice (spacing H/2) times the cell volume: a discrete partition
  // of unity to within a few percent.
  const float H = 1.0f, s = 0.5f;
  const SphKernel K = SphKernel::make(GetParam(), H);
  double sum = 0;
  for (int k = -3; k <= 3; ++k)
    for (int j = -3; j <= 3; ++j)
      for (int i = -3; i <= 3; ++i) sum += K.W(s * std::sqrt(float(i * i + j * j + k * k)));
  EXPECT_NEAR(sum * s * s * s, 1.0, 0.06);
}

// W_q (the surface splat's branch-free form) is W bit for bit: the reference is W itself, the
// form every other stage uses, at 100,001 radii r in [0, 1.2 H] (0 beyond the support). W_q is
// given W's own q = r (1/H).
TEST_P(KernelTest, BranchFreeFormIsWBitForBit) {
  const float H = 0.0123f;
  const SphKernel K = SphKernel::make(GetParam(), H);
  int differ = 0;
  for (int k = 0; k <= 100000; ++k) {
    const float r = 1.2f * H * k / 100000, q = r * K.inv_H;
    const float wq =
        K.type == KernelType::Cubic ? K.W_q<KernelType::Cubic>(q) : K.W_q<KernelType::Wendland>(q);
    if (wq != K.W(r)) ++differ;
  }
  EXPECT_EQ(differ, 0);
}

TEST_P(KernelTest, CompactSupportAndPositive) {
  const SphKernel K = SphKernel::make(GetParam(), 2.0f);
  EXPECT_EQ(K.W(2.0f), 0.0f);
  EXPECT_EQ(K.W(2.5f), 0.0f);
  EXPECT_EQ(K.dWdr_over_r(2.0f), 0.0f);
  EXPECT_EQ(K.dWdr_over_r(3.0f), 0.0f);
  for (int i = 0; i < 200; ++i) {
    const float r = 2.0f * i / 200.0f;
    EXPECT_GT(K.W(r), 0.0f) << r;
    EXPECT_LE(K.W(r + 0.01f), K.W(r)) << "monotone at " << r;
  }
}

namespace {
// The textbook forms in double, written from the papers with the smoothing length h, not from
// kernels/sph_kernel.h's support-radius polynomials:
// Monaghan 1992 (Ann. Rev. Astron. Astrophys. 30, Eq. 2.6 with the 3-D sigma = 1/pi), h = H/2:
//   W = 1/(pi h^3) (1 - 3/2 u^2 + 3/4 u^3) for u < 1, 1/(4 pi h^3) (2 - u)^3 for 1 <= u < 2;
// Wendland 1995 C2 in 3-D as Dehnen & Aly 2012 (Table 1) normalise it, support H:
//   W = 21/(2 pi H^3) (1 - q)^4 (1 + 4 q).
// Returns W (1/m^3) and dW/dr (1/m^4).
void textbook(KernelType t, double H, double r, double& W, double& dW) {
  W = dW = 0;
  if (t == KernelType::Cubic) {
    const double h = 0.5 * H, u = r / h, c = 1.0 / (M_PI * h * h * h);
    if (u < 1) {
      W = c * (1 - 1.5 * u * u + 0.75 * u * u * u);
      dW = c * (-3 * u + 2.25 * u * u) / h;
    } else if (u < 2) {
      W = 0.25 * c * (2 - u) * (2 - u) * (2 - u);
      dW = -0.75 * c * (2 - u) * (2 - u) / h;
    }
    return;
  }
  const double q = r / H, c = 21.0 / (2 * M_PI * H * H * H);
  if (q < 1) {
    W = c * std::pow(1 - q, 4) * (1 + 4 * q);
    dW = c * (-20 * q * std::pow(1 - q, 3)) / H;
  }
}
}  // namespace

TEST_P(KernelTest, MatchesTheTextbookFormAndItsDerivative) {
  // W, dW/dr and the gradient vector against the papers' forms (above) at random offsets.
  const float H = 0.05f;
  const SphKernel K = SphKernel::make(GetParam(), H);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-H, H);
  double worst_w = 0, worst_g = 0;
  for (int t = 0; t < 500; ++t) {
    const Vec3 d{u(rng), u(rng), u(rng)};
    const float r = norm(d);
    double W, dW;
    textbook(GetParam(), H, r, W, dW);
    const double Wmax = K.sigma, gmax = K.sigma / H;  // scales of W and dW/dr
    worst_w = std::max(worst_w, std::abs(K.W(r) - W) / Wmax);
    const Vec3 g = K.gradW(d, r);  // = dW/dr d / r
    if (r > 0) {
      const double e[3] = {g.x - dW * d.x / r, g.y - dW * d.y / r, g.z - dW * d.z / r};
      worst_g = std::max(worst_g, std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / gmax);
    }
  }
  std::printf("against the textbook form: W %.2e, grad W %.2e (of the kernel's scale)\n", worst_w,
              worst_g);
  EXPECT_LT(worst_w, 1e-5);
  EXPECT_LT(worst_g, 1e-5);
}

TEST_P(KernelTest, GradientHasTheUnitFirstMoment) {
  // The identity every SPH gradient estimate rests on: -int x_a dW/dx_b dV = delta_ab, i.e.
  // (4 pi / 3) int_0^H r^3 (-dW/dr) dr = 1 (Monaghan 1992, Sec. 2). A gradient off by a
  // constant factor or of the wrong sign fails it.
  const float H = 0.037f;
  const SphKernel K = SphKernel::make(GetParam(), H);
  const double s = radial_integral(H, [&](double r) {
    return (4 * M_PI / 3) * r * r * r * (-double(K.dWdr_over_r(float(r))) * r);
  });
  EXPECT_NEAR(s, 1.0, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest,
                         ::testing::Values(KernelType::Cubic, KernelType::Wendland),
                         [](const auto& info) {
                           return info.param == KernelType::Cubic ? "Cubic" : "Wendland";
                         });
