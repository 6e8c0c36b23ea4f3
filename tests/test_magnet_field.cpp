// Magnet fields against analytic magnetostatics (Jackson, Classical Electrodynamics, 3rd ed.,
// Sec. 5.6 and 5.10): the dipole field is minus the gradient of the scalar potential
// phi = (m.r)/(4 pi r^3), divergence- and curl-free outside the body, uniform -M/3 inside the
// spherical body, its Jacobian matches finite differences; the sphere and a scene of several
// magnets against the field of their surface magnetic charge (an independent quadrature).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "kernels/magnet_field.h"
#include "kernels/magnet_set.h"

using namespace ferro;

namespace {
double potential(const DipoleMagnet& d, double x, double y, double z) {
  const double rx = x - d.position.x, ry = y - d.position.y, rz = z - d.position.z;
  const double r = std::sqrt(rx * rx + ry * ry + rz * rz);
  return (d.moment.x * rx + d.moment.y * ry + d.moment.z * rz) / (4 * M_PI * r * r * r);
}
// -grad phi by central differences in double (the reference for the field).
void minus_grad_potential(const DipoleMagnet& d, double x, double y, double z, double h[3]) {
  const double e = 1e-6;
  h[0] = -(potential(d, x + e, y, z) - potential(d, x - e, y, z)) / (2 * e);
  h[1] = -(potential(d, x, y + e, z) - potential(d, x, y - e, z)) / (2 * e);
  h[2] = -(potential(d, x, y, z + e) - potential(d, x, y, z - e)) / (2 * e);
}
}  // namespace

TEST(MagnetField, DipoleIsMinusGradientOfScalarPotential) {
  DipoleMagnet d{make_vec3(0.01f, -0.02f, -0.05f), make_vec3(0.3f, -0.1f, 2.0f), 0.01f};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int t = 0; t < 200; ++t) {
    const double x = u(rng), y = u(rng), z = u(rng);
    const Vec3 q = make_vec3(float(x), float(y), float(z));
    if (norm(q - d.position) < 2 * d.radius) continue;
    double ref[3];
    minus_grad_potential(d, x, y, z, ref);
    const double hx = ref[0], hy = ref[1], hz = ref[2];
    const Vec3 h = dipole_field(d, q);
    const double scale = std::sqrt(hx * hx + hy * hy + hz * hz);
    EXPECT_NEAR(h.x, hx, 1e-4 * scale);
    EXPECT_NEAR(h.y, hy, 1e-4 * scale);
    EXPECT_NEAR(h.z, hz, 1e-4 * scale);
  }
}

TEST(MagnetField, OnAxisAndEquatorialValues) {
  // |H| on the axis is 2m/(4 pi r^3), on the equator m/(4 pi r^3) pointing against m.
  DipoleMagnet d{make_vec3(0, 0, 0), make_vec3(0, 0, 1.5f), 0.005f};
  const float r = 0.04f, ref = 1.5f / (4 * float(M_PI) * r * r * r);
  const Vec3 ax = dipole_field(d, make_vec3(0, 0, r)), eq = dipole_field(d, make_vec3(r, 0, 0));
  EXPECT_NEAR(ax.z, 2 * ref, 1e-5 * ref);
  EXPECT_NEAR(ax.x, 0, 1e-6 * ref);
  EXPECT_NEAR(eq.z, -ref, 1e-5 * ref);
}

TEST(MagnetField, InsideTheBodyIsMinusMOverThree) {
  // Uniformly magnetized sphere: H_in = -M/3; B_in = mu0 (H + M) = (2/3) mu0 M, and at the
  // pole the outside field's B = mu0 H equals it (normal B continuous).
  const float R = 0.01f;
  DipoleMagnet d{make_vec3(0, 0, 0), make_vec3(0, 0, 0.8f), R};
  const float M = 0.8f / (4.0f / 3.0f * float(M_PI) * R * R * R);
  const Vec3 hin = dipole_field(d, make_vec3(0.002f, 0.001f, -0.003f));
  EXPECT_NEAR(hin.z, -M / 3, 1e-5 * M);
  const Vec3 hpole = dipole_field(d, make_vec3(0, 0, R * 1.000001f));
  EXPECT_NEAR(hpole.z, hin.z + M, 1e-3 * M);  // B_n continuous: H_out = H_in + M at the pole
}

TEST(MagnetField, GradientMatchesFiniteDifferencesAndIsDivergenceFree) {
  DipoleMagnet d{make_vec3(0, 0, -0.03f), make_vec3(-0.4f, 0.7f, 1.2f), 0.01f};
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-0.08f, 0.08f);
  for (int t = 0; t < 100; ++t) {
    const Vec3 q = make_vec3(u(rng), u(rng), u(rng));
    if (norm(q - d.position) < 2 * d.radius) continue;
    const Mat3 g = dipole_field_gradient(d, q);
    float scale = 0;
    for (auto& row : g.m)
      for (float v : row) scale = std::max(scale, std::abs(v));
    // Reference: central differences of the double-precision field -grad phi.
    const double e = 1e-5, xq[3] = {q.x, q.y, q.z};
    for (int j = 0; j < 3; ++j) {
      double xp[3] = {xq[0], xq[1], xq[2]}, xm[3] = {xq[0], xq[1], xq[2]};
      xp[j] += e;
      xm[j] -= e;
      double hp[3], hm[3];
      minus_grad_potential(d, xp[0], xp[1], xp[2], hp);
      minus_grad_potential(d, xm[0], xm[1], xm[2], hm);
      for (int i = 0; i < 3; ++i)
        EXPECT_NEAR(g.m[i][j], (hp[i] - hm[i]) / (2 * e), 1e-3 * scale) << i << j;
    }
    EXPECT_NEAR(g.m[0][0] + g.m[1][1] + g.m[2][2], 0.0f, 1e-5f * scale);  // div H = 0
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(g.m[i][j], g.m[j][i], 1e-5f * scale);  // curl 0
  }
}

namespace {
// The field of surface magnetic charge sigma = M.n (Jackson Sec. 5.9, the Coulombian model),
// H(x) = 1/(4 pi) int sigma (x - x') / |x - x'|^3 dA', by the midpoint rule in double: a
// reference that shares nothing with kernels/magnet_field.h or kernels/magnet_bar.h. Accurate
// (1e-4) at points more than ~0.2 of the body's size from its surface.
void add_charge(double sigma_dA, const double xs[3], const double x[3], double h[3]) {
  const double d[3] = {x[0] - xs[0], x[1] - xs[1], x[2] - xs[2]};
  const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], ir3 = 1 / (r2 * std::sqrt(r2));
  for (int i = 0; i < 3; ++i) h[i] += sigma_dA * d[i] * ir3 / (4 * M_PI);
}
// A sphere of radius R at c, magnetization M along z: sigma = M cos(theta).
void sphere_charge_field(double R, const double c[3], double M, const double x[3], double h[3]) {
  h[0] = h[1] = h[2] = 0;
  const int nt = 400, np = 800;
  for (int a = 0; a < nt; ++a) {
    const double th = (a + 0.5) * M_PI / nt;
    for (int b = 0; b < np; ++b) {
      const double ph = (b + 0.5) * 2 * M_PI / np;
      const double n[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      const double xs[3] = {c[0] + R * n[0], c[1] + R * n[1], c[2] + R * n[2]};
      const double dA = R * R * std::sin(th) * (M_PI / nt) * (2 * M_PI / np);
      add_charge(M * n[2] * dA, xs, x, h);
    }
  }
}
// A box (centre c, half-extents e) magnetized M along z: charge +M on the top face, -M below.
void bar_charge_field(const double c[3], const double e[3], double M, const double x[3],
                      double h[3]) {
  h[0] = h[1] = h[2] = 0;
  const int n = 300;
  const double dA = (2 * e[0] / n) * (2 * e[1] / n);
  for (int side = -1; side <= 1; side += 2)
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const double xs[3] = {c[0] - e[0] + (a + 0.5) * 2 * e[0] / n,
                              c[1] - e[1] + (b + 0.5) * 2 * e[1] / n, c[2] + side * e[2]};
        add_charge(side * M * dA, xs, x, h);
      }
}
}  // namespace

TEST(MagnetField, SphereMatchesItsSurfaceChargeIntegral) {
  // The dipole magnet with a spherical body against the field of its own surface charge:
  // outside, the dipole of moment M V; inside, uniform -M/3 (neither formula is used).
  const double R = 0.01, c[3] = {0.003, -0.002, 0.001}, M = 6e5;
  DipoleMagnet d{make_vec3(float(c[0]), float(c[1]), float(c[2])),
                 make_vec3(0, 0, float(M * 4.0 / 3.0 * M_PI * R * R * R)), float(R)};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst[2] = {0, 0};  // inside (within 0.7 R), outside (1.3 R to 3.3 R)
  for (int k = 0; k < 30; ++k) {
    const bool inside = k < 15;
    double q[3], r;
    do {
      q[0] = u(rng), q[1] = u(rng), q[2] = u(rng);
      r = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    } while (r > 1 || r < 0.05);
    const double dist = inside ? 0.7 * R * r : R * (1.3 + 2.0 * r);
    const double x[3] = {c[0] + dist * q[0] / r, c[1] + dist * q[1] / r, c[2] + dist * q[2] / r};
    double h[3];
    sphere_charge_field(R, c, M, x, h);
    const Vec3 f = dipole_field(d, make_vec3(float(x[0]), float(x[1]), float(x[2])));
    const double e = std::sqrt((f.x - h[0]) * (f.x - h[0]) + (f.y - h[1]) * (f.y - h[1]) +
                               (f.z - h[2]) * (f.z - h[2])) /
                     std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    worst[inside ? 0 : 1] = std::max(worst[inside ? 0 : 1], e);
  }
  const double worst_in = worst[0], worst_out = worst[1];
  std::printf("sphere vs its surface charge: inside worst %.2e, outside worst %.2e relative\n",
              worst_in, worst_out);
  EXPECT_LT(worst_in, 1e-3);
  EXPECT_LT(worst_out, 1e-3);
}

TEST(MagnetField, SceneSumsEveryMagnetAndItsGradient) {
  // A scene of a dipole, two bars (one magnetized downward) and a uniform field: the set's field
  // against the sum of independent references (the dipole's scalar potential, each bar's pole
  // charges, the uniform value), and its Jacobian against central differences of that sum.
  MagnetSet s;
  s.n = 4;
  s.m[0].kind = MagnetKind::Dipole;
  s.m[0].dipole = DipoleMagnet{make_vec3(0.05f, 0, -0.02f), make_vec3(0.2f, 0, 1.0f), 0.005f};
  const double c1[3] = {0, 0, -0.03}, e1[3] = {0.01, 0.015, 0.02}, M1 = 8e5;
  const double c2[3] = {-0.02, 0.04, 0.05}, e2[3] = {0.008, 0.008, 0.012}, M2 = -5e5;
  s.m[1].kind = s.m[2].kind = MagnetKind::Bar;
  s.m[1].bar.center = make_vec3(float(c1[0]), float(c1[1]), float(c1[2]));
  s.m[1].bar.half = make_vec3(float(e1[0]), float(e1[1]), float(e1[2]));
  s.m[1].bar.magnetization = make_vec3(0, 0, float(M1));
  s.m[2].bar.center = make_vec3(float(c2[0]), float(c2[1]), float(c2[2]));
  s.m[2].bar.half = make_vec3(float(e2[0]), float(e2[1]), float(e2[2]));
  s.m[2].bar.magnetization = make_vec3(0, 0, float(M2));
  s.m[3].kind = MagnetKind::Uniform;
  s.m[3].uniform = make_vec3(1e3f, -2e3f, 5e3f);
  auto reference = [&](const double x[3], double h[3]) {
    double a[3], b[3];
    minus_grad_potential(s.m[0].dipole, x[0], x[1], x[2], h);
    bar_charge_field(c1, e1, M1, x, a);
    bar_charge_field(c2, e2, M2, x, b);
    const double u[3] = {1e3, -2e3, 5e3};
    for (int i = 0; i < 3; ++i) h[i] += a[i] + b[i] + u[i];
  };
  const double pts[][3] = {{0.02, 0.03, 0.0},   {-0.03, -0.02, 0.01}, {0.0, 0.0, 0.005},
                           {0.04, 0.03, 0.04},  {-0.04, 0.01, -0.02}, {0.01, 0.05, 0.02},
                           {0.03, -0.03, -0.01}};
  double worst_h = 0, worst_g = 0;
  for (const auto& x : pts) {
    double h[3];
    reference(x, h);
    const Vec3 q = make_vec3(float(x[0]), float(x[1]), float(x[2]));
    const Vec3 f = external_field(s, q);
    const double hn = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    worst_h =
        std::max(worst_h, std::sqrt((f.x - h[0]) * (f.x - h[0]) + (f.y - h[1]) * (f.y - h[1]) +
                                    (f.z - h[2]) * (f.z - h[2])) /
                              hn);
    const Mat3 g = external_field_gradient(s, q);
    const double step = 1e-4;
    double gn = 0, ge = 0;
    for (int j = 0; j < 3; ++j) {
      double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]}, hp[3], hm[3];
      xp[j] += step;
      xm[j] -= step;
      reference(xp, hp);
      reference(xm, hm);
      for (int i = 0; i < 3; ++i) {
        const double fd = (hp[i] - hm[i]) / (2 * step);
        gn = std::max(gn, std::abs(fd));
        ge = std::max(ge, std::abs(g.m[i][j] - fd));
      }
    }
    worst_g = std::max(worst_g, ge / gn);
  }
  std::printf(
      "scene of 4 magnets vs independent references: field worst %.2e, Jacobian worst "
      "%.2e relative\n",
      worst_h, worst_g);
  EXPECT_LT(worst_h, 1e-3);
  EXPECT_LT(worst_g, 1e-2);
}
