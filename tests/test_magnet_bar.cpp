// Field of a uniformly magnetized cuboid (kernels/magnet_bar.h) against independent references:
//  - a volume integral of point dipoles (Jackson, Classical Electrodynamics, 3rd ed., Eq. 5.56:
//    H = (3 (m.r^) r^ - m) / (4 pi r^3)) by composite Gauss-Legendre quadrature in double;
//  - the closed-form corner sums of Furlani, "Permanent Magnet and Electromechanical Devices"
//    (2001) and Akoun & Yonnet (1984), written out plainly in double (atan of the corner
//    terms, logs with the R - v form for v < 0): a different evaluation than the header's,
//    itself checked against the dipole quadrature below;
//  - exact statements: the demagnetizing factor 1/3 at a cube's centre, the jump conditions of
//    B_n and H_t across a face, curl H = 0 and div H = 0 off the surfaces, and the on-axis field
//    of a square-section bar from the solid angle of a square.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "kernels/magnet_bar.h"

using namespace ferro;

namespace {

struct D3 {
  double v[3];
};

// The bar in double, axes as rows e[a].
struct RefBar {
  double c[3], h[3], e[3][3], m[3];
};

RefBar to_ref(const BarMagnet& b) {
  RefBar r;
  const Vec3 e[3] = {b.ex, b.ey, b.ez};
  for (int i = 0; i < 3; ++i) {
    r.c[i] = (&b.center.x)[i];
    r.h[i] = (&b.half.x)[i];
    r.m[i] = (&b.magnetization.x)[i];
    for (int a = 0; a < 3; ++a) r.e[a][i] = (&e[a].x)[i];
  }
  return r;
}

void to_local(const RefBar& b, const double p[3], double x[3], double m[3]) {
  for (int a = 0; a < 3; ++a) {
    x[a] = m[a] = 0;
    for (int i = 0; i < 3; ++i) {
      x[a] += b.e[a][i] * (p[i] - b.c[i]);
      m[a] += b.e[a][i] * b.m[i];
    }
  }
}

D3 to_world(const RefBar& b, const double hl[3]) {
  D3 h;
  for (int i = 0; i < 3; ++i) h.v[i] = b.e[0][i] * hl[0] + b.e[1][i] * hl[1] + b.e[2][i] * hl[2];
  return h;
}

// Plain corner sums in double: H_i = (1/4pi) sum_k T_ik M_k, T_cc = sum s atan(X_a X_b/(X_c R)),
// T_ab = -sum s ln(X_c + R), X = x - corner, s = product of the corner's signs.
D3 corner_sum_field(const RefBar& b, const double p[3]) {
  double x[3], m[3];
  to_local(b, p, x, m);
  double t[3][3] = {};
  for (int n = 0; n < 8; ++n) {
    double X[3], s = 1;
    for (int a = 0; a < 3; ++a) {
      const int side = (n >> a) & 1;
      X[a] = x[a] - (side ? -b.h[a] : b.h[a]);
      if (side) s = -s;
    }
    const double R = std::sqrt(X[0] * X[0] + X[1] * X[1] + X[2] * X[2]);
    for (int c = 0; c < 3; ++c) {
      const int a = (c + 1) % 3, bb = (c + 2) % 3;
      t[c][c] += s * std::atan(X[a] * X[bb] / (X[c] * R));
      const double lg =
          X[c] >= 0 ? std::log(X[c] + R) : std::log((X[a] * X[a] + X[bb] * X[bb]) / (R - X[c]));
      t[a][bb] -= s * lg;
    }
  }
  t[1][0] = t[0][1];
  t[2][1] = t[1][2];
  t[0][2] = t[2][0];
  double hl[3];
  for (int i = 0; i < 3; ++i)
    hl[i] = (t[i][0] * m[0] + t[i][1] * m[1] + t[i][2] * m[2]) / (4 * M_PI);
  return to_world(b, hl);
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0);
  w.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

// H (and, if g is given, dH_i/dx_j) of the bar as the volume integral of point dipoles M dV,
// composite Gauss-Legendre: `order` nodes on each of ~`panels` panels along the longest edge.
D3 dipole_quadrature(const RefBar& b, const double p[3], int panels, int order,
                     double g[3][3] = nullptr) {
  double x[3], m[3];
  to_local(b, p, x, m);
  std::vector<double> gx, gw;
  gauss_legendre(order, gx, gw);
  const double hmax = std::max({b.h[0], b.h[1], b.h[2]});
  std::vector<double> nodes[3], weights[3];
  for (int a = 0; a < 3; ++a) {
    const int np = std::max(1, int(std::ceil(panels * b.h[a] / hmax)));
    const double len = 2 * b.h[a] / np;
    for (int k = 0; k < np; ++k)
      for (int i = 0; i < order; ++i) {
        nodes[a].push_back(-b.h[a] + len * (k + 0.5 * (gx[i] + 1)));
        weights[a].push_back(0.5 * len * gw[i]);
      }
  }
  double hl[3] = {0, 0, 0}, gl[3][3] = {};
  for (size_t i = 0; i < nodes[0].size(); ++i)
    for (size_t j = 0; j < nodes[1].size(); ++j)
      for (size_t k = 0; k < nodes[2].size(); ++k) {
        const double w = weights[0][i] * weights[1][j] * weights[2][k] / (4 * M_PI);
        const double r[3] = {x[0] - nodes[0][i], x[1] - nodes[1][j], x[2] - nodes[2][k]};
        const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], ir2 = 1 / r2;
        const double ir3 = ir2 / std::sqrt(r2), mr = m[0] * r[0] + m[1] * r[1] + m[2] * r[2];
        for (int a = 0; a < 3; ++a) hl[a] += w * ir3 * (3 * mr * ir2 * r[a] - m[a]);
        if (g)
          for (int a = 0; a < 3; ++a)
            for (int c = 0; c < 3; ++c)
              gl[a][c] +=
                  3 * w * ir3 * ir2 *
                  ((a == c ? mr : 0) + m[a] * r[c] + m[c] * r[a] - 5 * mr * r[a] * r[c] * ir2);
      }
  if (g)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        g[i][j] = 0;
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) g[i][j] += b.e[a][i] * gl[a][c] * b.e[c][j];
      }
  return to_world(b, hl);
}

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
double rel_err(Vec3 h, const D3& ref) {
  const double d[3] = {h.x - ref.v[0], h.y - ref.v[1], h.z - ref.v[2]};
  return norm3(d) / norm3(ref.v);
}

// Orthonormal frame from two angles plus a twist (none along a world axis).
void frame(double th, double ph, double ps, Vec3& ex, Vec3& ey, Vec3& ez) {
  const double z[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
  double u[3] = {-std::sin(ph), std::cos(ph), 0};  // perpendicular to z
  double v[3] = {z[1] * u[2] - z[2] * u[1], z[2] * u[0] - z[0] * u[2], z[0] * u[1] - z[1] * u[0]};
  const double c = std::cos(ps), s = std::sin(ps);
  double x[3], y[3];
  for (int i = 0; i < 3; ++i) {
    x[i] = c * u[i] + s * v[i];
    y[i] = -s * u[i] + c * v[i];
  }
  ex = make_vec3(float(x[0]), float(x[1]), float(x[2]));
  ey = make_vec3(float(y[0]), float(y[1]), float(y[2]));
  ez = make_vec3(float(z[0]), float(z[1]), float(z[2]));
}

BarMagnet make_bar(Vec3 half, Vec3 m, bool rotated) {
  BarMagnet b;
  b.center = make_vec3(0.012f, -0.007f, 0.02f);
  b.half = half;
  if (rotated) frame(0.83, 0.41, 0.27, b.ex, b.ey, b.ez);
  b.magnetization = m;
  return b;
}

// World point from local coordinates.
Vec3 world_point(const BarMagnet& b, double x, double y, double z) {
  return b.center + float(x) * b.ex + float(y) * b.ey + float(z) * b.ez;
}

// Distance from a local point to the cuboid (0 inside).
double outside_distance(const BarMagnet& b, const double x[3]) {
  double s = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = std::max(0.0, std::abs(x[a]) - double((&b.half.x)[a]));
    s += d * d;
  }
  return std::sqrt(s);
}

double frob(const double g[3][3]) {
  double s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += g[i][j] * g[i][j];
  return std::sqrt(s);
}

}  // namespace

TEST(MagnetBar, ReferencesAgree) {
  // The two double references (corner sums, dipole quadrature with 8 panels x 10 nodes) agree
  // to 1e-9 outside the bar (measured 1e-14 .. 8e-11).
  const BarMagnet b =
      make_bar(make_vec3(0.004f, 0.007f, 0.02f), make_vec3(3e5f, -5e5f, 8e5f), true);
  const RefBar r = to_ref(b);
  const double pts[4][3] = {
      {0.01, 0.0, 0.025}, {0.0, 0.02, -0.03}, {0.03, 0.03, 0.0}, {0.006, 0.009, 0.0}};
  for (const auto& x : pts) {
    const Vec3 q = world_point(b, x[0], x[1], x[2]);
    const double p[3] = {q.x, q.y, q.z};
    const D3 a = corner_sum_field(r, p), c = dipole_quadrature(r, p, 8, 10);
    const double d[3] = {a.v[0] - c.v[0], a.v[1] - c.v[1], a.v[2] - c.v[2]};
    EXPECT_LT(norm3(d), 1e-9 * norm3(c.v));
  }
}

TEST(MagnetBar, MatchesDipoleVolumeIntegralOutside) {
  // 200 points per case at 0.2x to 5x the bar's size (its longest edge) from its surface, all
  // directions; reference: 4 panels x 8 Gauss-Legendre nodes per longest edge of point dipoles
  // (within 3e-9 of the corner sums at these distances). Measured worst 2.3e-6; bound 1e-5.
  struct Case {
    Vec3 half, m;
    bool rotated;
  };
  const Case cases[] = {
      {make_vec3(0.004f, 0.007f, 0.02f), make_vec3(0, 0, 9e5f), false},         // M along the axis
      {make_vec3(0.004f, 0.007f, 0.02f), make_vec3(3e5f, -5e5f, 8e5f), false},  // oblique M
      {make_vec3(0.004f, 0.007f, 0.02f), make_vec3(3e5f, -5e5f, 8e5f), true},   // rotated bar
      {make_vec3(0.01f, 0.01f, 0.01f), make_vec3(-2e5f, 6e5f, 1e5f), true},     // cube
      {make_vec3(0.02f, 0.02f, 0.002f), make_vec3(1e5f, 2e5f, 7e5f), true},     // plate
  };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), f(0.2, 5.0);
  for (const Case& c : cases) {
    const BarMagnet b = make_bar(c.half, c.m, c.rotated);
    const RefBar r = to_ref(b);
    const double size = 2 * std::max({c.half.x, c.half.y, c.half.z});
    double worst = 0;
    for (int n = 0; n < 200;) {
      // A direction, then the distance along it where the gap to the surface is f * size.
      double d[3] = {u(rng), u(rng), u(rng)};
      const double dn = norm3(d), want = f(rng) * size;
      double lo = 0, hi = 10 * size;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi),
                     x[3] = {mid * d[0] / dn, mid * d[1] / dn, mid * d[2] / dn};
        (outside_distance(b, x) < want ? lo : hi) = mid;
      }
      const Vec3 q = world_point(b, lo * d[0] / dn, lo * d[1] / dn, lo * d[2] / dn);
      const double p[3] = {q.x, q.y, q.z};
      const double e = rel_err(bar_field(b, q), dipole_quadrature(r, p, 4, 8));
      worst = std::max(worst, e);
      ++n;
    }
    EXPECT_LT(worst, 1e-5) << c.half.x << " " << c.half.y << " " << c.half.z;
  }
}

TEST(MagnetBar, MatchesCornerSumsEverywhere) {
  // Inside, near the surface and out to the far-field switch and beyond, against the double
  // corner sums; bars of aspect ratio 1 to 40. Measured worst 1.1e-5 (the 20:1 needle just
  // inside the switch radius), 3.3e-6 for aspect <= 5, ~6e-7 beyond the switch; bound 3e-5.
  const Vec3 halves[] = {make_vec3(0.01f, 0.01f, 0.01f), make_vec3(0.004f, 0.007f, 0.02f),
                         make_vec3(0.001f, 0.001f, 0.02f), make_vec3(0.02f, 0.0005f, 0.01f)};
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (const Vec3& half : halves) {
    const BarMagnet b = make_bar(half, make_vec3(3e5f, -5e5f, 8e5f), true);
    const RefBar r = to_ref(b);
    const double hn = norm(half);
    for (double f : {0.2, 0.5, 1.0, 2.0, 4.0, 4.99, 5.01, 8.0, 10.1, 30.0}) {
      double worst = 0;
      for (int n = 0; n < 300; ++n) {
        double d[3] = {g(rng), g(rng), g(rng)};
        const double s = f * hn / norm3(d);
        const Vec3 q = world_point(b, s * d[0], s * d[1], s * d[2]);
        const double p[3] = {q.x, q.y, q.z};
        worst = std::max(worst, rel_err(bar_field(b, q), corner_sum_field(r, p)));
      }
      EXPECT_LT(worst, 3e-5) << "r/|half| " << f << " half " << half.x << " " << half.y << " "
                             << half.z;
    }
  }
}

TEST(MagnetBar, FarFieldIsTheDipoleOfMomentMV) {
  // At 30x and 50x the size the dipole of moment M V agrees to the octupole correction,
  // ~(size/r)^2 (measured 5.2e-4 and 1.9e-4); at 1000x to float accuracy (measured 7.5e-7).
  const BarMagnet b =
      make_bar(make_vec3(0.004f, 0.007f, 0.02f), make_vec3(3e5f, -5e5f, 8e5f), true);
  const float vol = 8 * b.half.x * b.half.y * b.half.z;
  const DipoleMagnet dip{b.center, vol * b.magnetization, 0.0f};
  const double size = 2 * 0.02;
  std::mt19937 rng(2);
  std::normal_distribution<float> g(0, 1);
  for (double f : {30.0, 50.0, 1000.0}) {
    double worst = 0;
    for (int n = 0; n < 200; ++n) {
      Vec3 d = make_vec3(g(rng), g(rng), g(rng));
      const Vec3 q = b.center + float(f * size / norm(d)) * d;
      const Vec3 h = bar_field(b, q), hd = dipole_field(dip, q);
      worst = std::max(worst, double(norm(h - hd) / norm(hd)));
    }
    EXPECT_LT(worst, f < 100 ? 1e-3 : 5e-6) << f;
  }
}

TEST(MagnetBar, CubeCentreIsMinusMOverThree) {
  // Demagnetizing factor 1/3 at a cube's centre by symmetry, any M direction and orientation;
  // and the gradient there vanishes (H is even under inversion through the centre). Measured
  // 4e-8 relative.
  for (bool rotated : {false, true}) {
    const Vec3 m = make_vec3(3e5f, -5e5f, 8e5f);
    const BarMagnet b = make_bar(make_vec3(0.01f, 0.01f, 0.01f), m, rotated);
    const Vec3 h = bar_field(b, b.center);
    EXPECT_LT(norm(h + (1.0f / 3.0f) * m), 1e-5f * norm(m));
    const Mat3 gm = bar_field_gradient(b, b.center);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(gm.m[i][j], 0.0f, 1e-5f * norm(m) / 0.01f);
  }
}

TEST(MagnetBar, JumpConditionsAcrossFaces) {
  // B = mu0 (H + M): n.(H_out - H_in) = M.n (normal B continuous), tangential H continuous.
  // Points at +-1e-4 of the size (and +-2e-4) on both sides of each face, at least 10% of an
  // edge from the face's edges, rotated bar, oblique M. Measured 1.6e-6 |M|; bound 2e-5 |M|.
  const Vec3 m = make_vec3(3e5f, -5e5f, 8e5f);
  const BarMagnet b = make_bar(make_vec3(0.004f, 0.007f, 0.02f), m, true);
  const Vec3 e[3] = {b.ex, b.ey, b.ez};
  const float h[3] = {b.half.x, b.half.y, b.half.z}, eps = 1e-4f * 0.04f;
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-0.9f, 0.9f);
  for (int c = 0; c < 3; ++c)
    for (float side : {-1.0f, 1.0f})
      for (int n = 0; n < 20; ++n) {
        const int a = (c + 1) % 3, bb = (c + 2) % 3;
        const Vec3 normal = side * e[c];
        const Vec3 on =
            b.center + side * h[c] * e[c] + u(rng) * h[a] * e[a] + u(rng) * h[bb] * e[bb];
        // Jump over +-eps and +-2 eps, Richardson-extrapolated to zero width (removes the
        // O(eps) change of the smooth field, ~1e-3 M this close to an edge).
        const Vec3 j1 = bar_field(b, on + eps * normal) - bar_field(b, on - eps * normal);
        const Vec3 j2 = bar_field(b, on + 2 * eps * normal) - bar_field(b, on - 2 * eps * normal);
        const Vec3 dh = 2.0f * j1 - j2;
        const float jump_n = dot(dh, normal);
        EXPECT_NEAR(jump_n, dot(m, normal), 2e-5f * norm(m)) << c << " " << side;
        const Vec3 dt = dh - jump_n * normal;
        EXPECT_LT(norm(dt), 2e-5f * norm(m)) << c << " " << side;
      }
}

TEST(MagnetBar, GradientMatchesFiniteDifferencesSymmetricTraceless) {
  // Reference: up to r = 6 |half| central differences (step 1e-6 |half| max(1, r^2/|half|^2)) of
  // the double corner sums; beyond, the analytic Jacobian of a 12^3-node dipole quadrature.
  // Inside and outside; symmetric and traceless to float rounding. Measured worst 8e-6
  // (Frobenius, relative); bound 3e-5.
  const Vec3 halves[] = {make_vec3(0.01f, 0.01f, 0.01f), make_vec3(0.004f, 0.007f, 0.02f),
                         make_vec3(0.02f, 0.0005f, 0.01f)};
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 1);
  for (const Vec3& half : halves) {
    const BarMagnet b = make_bar(half, make_vec3(3e5f, -5e5f, 8e5f), true);
    const RefBar r = to_ref(b);
    const double hn = norm(half);
    for (double f : {0.3, 0.7, 1.2, 2.0, 3.0, 4.9, 5.1, 9.9, 10.1, 100.0}) {
      double worst = 0;
      for (int n = 0; n < 100; ++n) {
        double d[3] = {g(rng), g(rng), g(rng)};
        const double s = f * hn / norm3(d);
        const Vec3 q = world_point(b, s * d[0], s * d[1], s * d[2]);
        const double p[3] = {q.x, q.y, q.z};
        double ref[3][3];
        if (f < 6) {
          const double st = 1e-6 * hn * std::max(1.0, f * f);
          for (int j = 0; j < 3; ++j) {
            double pp[3] = {p[0], p[1], p[2]}, pm[3] = {p[0], p[1], p[2]};
            pp[j] += st;
            pm[j] -= st;
            const D3 hp = corner_sum_field(r, pp), hm = corner_sum_field(r, pm);
            for (int i = 0; i < 3; ++i) ref[i][j] = (hp.v[i] - hm.v[i]) / (2 * st);
          }
        } else {
          dipole_quadrature(r, p, 1, 12, ref);
        }
        const Mat3 gm = bar_field_gradient(b, q);
        double diff[3][3], gd[3][3];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            diff[i][j] = gm.m[i][j] - ref[i][j];
            gd[i][j] = gm.m[i][j];
          }
        const double scale = frob(ref);
        worst = std::max(worst, frob(diff) / scale);
        EXPECT_LT(std::abs(gd[0][0] + gd[1][1] + gd[2][2]), 1e-6 * scale);  // div H = 0
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < i; ++j)
            EXPECT_LT(std::abs(gd[i][j] - gd[j][i]), 1e-6 * scale);  // curl H = 0
      }
      EXPECT_LT(worst, 3e-5) << "r/|half| " << f << " half " << half.x << " " << half.y << " "
                             << half.z;
    }
  }
}

TEST(MagnetBar, OnAxisFieldOfSquareSectionBar) {
  // Square a x a section, length L, M along the axis z. On the axis H_z = (M / 4 pi)
  // (Omega(z1) - Omega(z2)), Omega(t) = 4 atan(a^2 / (4 t sqrt(a^2/2 + t^2))) the solid angle of
  // the a x a square at signed distance t; z1 = z - L/2, z2 = z + L/2 (near and far face):
  // H_z = (M/pi) [atan(a^2/(4 z1 sqrt(a^2/2 + z1^2))) - atan(a^2/(4 z2 sqrt(a^2/2 + z2^2)))].
  // Outside, inside (the demagnetizing field) and just across both faces; measured 8e-7 relative.
  const double a = 0.01, len = 0.03, M = 8e5;
  BarMagnet b;
  b.center = make_vec3(0, 0, 0);
  b.half = make_vec3(float(a / 2), float(a / 2), float(len / 2));
  b.magnetization = make_vec3(0, 0, float(M));
  auto closed_form = [&](double z) {
    const double z1 = z - len / 2, z2 = z + len / 2;
    auto term = [&](double t) { return std::atan(a * a / (4 * t * std::sqrt(a * a / 2 + t * t))); };
    return M / M_PI * (term(z1) - term(z2));
  };
  // Cross-check of the closed form itself against the dipole quadrature (outside, z = 0.03;
  // agrees to 2.5e-9 M).
  {
    const RefBar r = to_ref(b);
    const double p[3] = {0, 0, 0.03};
    EXPECT_NEAR(dipole_quadrature(r, p, 4, 8).v[2], closed_form(0.03), 1e-8 * M);
  }
  for (double z : {-0.2, -0.05, -0.0151, -0.0149, -0.01, 0.0, 0.007, 0.0149, 0.0151, 0.02, 0.04,
                   0.06, 0.1, 0.3}) {
    const Vec3 h = bar_field(b, make_vec3(0, 0, float(z)));
    const double ref = closed_form(z);
    EXPECT_NEAR(h.z, ref, 1e-7 * M + 3e-6 * std::abs(ref)) << z;
    EXPECT_NEAR(h.x, 0, 1e-6 * M) << z;
    EXPECT_NEAR(h.y, 0, 1e-6 * M) << z;
  }
}

TEST(MagnetBar, FiniteOnEdgesCornersAndFaces) {
  // Exactly on a face, an edge or a corner the exact field is one-sided or log-divergent; the
  // header returns finite values there (documented), never NaN.
  const BarMagnet b =
      make_bar(make_vec3(0.004f, 0.007f, 0.02f), make_vec3(3e5f, -5e5f, 8e5f), false);
  const float hx = 0.004f, hy = 0.007f, hz = 0.02f;
  const Vec3 pts[] = {
      make_vec3(hx, 0, 0),      make_vec3(0, -hy, 0.001f), make_vec3(0, 0, hz),       // faces
      make_vec3(hx, hy, 0),     make_vec3(-hx, 0, hz),     make_vec3(0, hy, -hz),     // edges
      make_vec3(hx, hy, hz),    make_vec3(-hx, -hy, -hz),                             // corners
      make_vec3(hx, hy, 0.03f), make_vec3(0.01f, hy, hz),  make_vec3(hx, 0.02f, hz),  // edge lines
      make_vec3(0, 0, 0)};
  for (const Vec3& p : pts) {
    const Vec3 q = b.center + p;
    const Vec3 h = bar_field(b, q);
    const Mat3 gm = bar_field_gradient(b, q);
    EXPECT_TRUE(is_finite(h.x) && is_finite(h.y) && is_finite(h.z))
        << p.x << " " << p.y << " " << p.z;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        EXPECT_TRUE(is_finite(gm.m[i][j])) << p.x << " " << p.y << " " << p.z;
  }
  // On the lines through the edges, outside the bar, the field is regular: it must match the
  // neighbourhood (the singular corner terms cancel).
  const RefBar r = to_ref(b);
  for (const Vec3& p :
       {make_vec3(hx, hy, 0.03f), make_vec3(0.01f, hy, hz), make_vec3(hx, 0.02f, hz)}) {
    const Vec3 q = b.center + p;
    const double pd[3] = {q.x + 1e-9, q.y + 1e-9, q.z + 1e-9};  // off the line
    EXPECT_LT(rel_err(bar_field(b, q), corner_sum_field(r, pd)), 1e-4);
  }
  // Zero volume: no field.
  BarMagnet flat = b;
  flat.half.z = 0;
  EXPECT_EQ(norm(bar_field(flat, make_vec3(0.01f, 0.02f, 0.03f))), 0.0f);
}
