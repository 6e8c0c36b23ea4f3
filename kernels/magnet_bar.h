// Exact field H (A/m) of a uniformly magnetized cuboid (struct BarMagnet, magnet_field.h) and its
// Jacobian dH_i/dx_j, for both backends (float only, no std:: calls, no recursion).
//
// Method: magnetic surface charges (Furlani, "Permanent Magnet and Electromechanical Devices",
// 2001; Akoun & Yonnet, IEEE Trans. Magn. 20, 1962 (1984)). In the bar's frame the
// local component M_c charges the faces x_c = +-h_c with sigma = +-M_c. With
// Phi(x) = int_box dV'/|x - x'|, H_i = (1/4pi) T_ik M_k, T_ik = d_i d_k Phi (the demagnetizing
// tensor is N = -T/4pi), and T is a sum over the 8 corners (signs s = +-1) of the classic terms
//   T_cc = sum s atan(X_a X_b / (X_c R))  = Omega(face +h_c) - Omega(face -h_c),
//   T_ab = -sum s ln(X_c + R)             = sum over the 4 edges along c of +-lambda,
// X = x - corner, R = |X|, Omega the signed solid angle of a face, lambda = ln((t1 + R1)/(t0 + R0))
// the integral of 1/R along an edge (t0 < t1 its ends' offsets from x along it).
// The Jacobian is d_i d_j d_k Phi M_k / 4pi: d_a d_a d_b Phi and d_0 d_1 d_2 Phi are derivatives
// of the edge sums T_ab, and d_a d_a d_a Phi = -(d_a d_b d_b Phi + d_a d_c d_c Phi) since Laplace
// Phi is constant off the surfaces: symmetric and traceless by construction, inside too.
//
// Float robustness (the plain corner sums lose ~ eps (r/h)^3 far away and are singular on
// the lines through the edges, where the exact sums are not):
//  - each face's Omega is two triangles' Van Oosterom-Strackee solid angles 2 atan2(N, D)
//    (IEEE Trans. Biomed. Eng. 30, 125 (1983)) with exact N = 4 h_a h_b t: relative accuracy far
//    away, continuous off the face, a 4 pi jump across it, no division by t. Where D's rounding
//    is large against |(N, D)| (near a face, next to the split diagonal) the corner form
//    sign(t) atan2(U V, |t| R) is used. The thinnest axis's T_cc comes from Laplace Phi =
//    -4 pi (inside), 0 (outside), since Omega(t0) - Omega(t1) cancels as ~ r/h_c;
//  - T_ab is evaluated in two forms, the lambda sum (exact along the edges; log1p of a ratio, no
//    ln(v + R) with v < 0) and the Q form (the second difference across the 4 edges of ln(t + R)
//    factored exactly, ln(t + R) = ln(rho^2) - ln(|t| + R) for t < 0), and the one with the
//    smaller rounding bound is taken; the Jacobian differentiates the same form analytically;
//  - beyond r = kBarFarRadius |half| from the centre the volume integral of the dipole field is
//    taken by 4x4x4-point Gauss-Legendre quadrature (exact for the multipoles up to degree 7,
//    truncation ~ (|half|/r)^8, ~1e-6 relative at the switch; 3x3x3 points beyond twice that
//    radius), at float accuracy however far.
// Relative error against double-precision references (tests/test_magnet_bar.cpp): H <= 4e-6 and
// Jacobian <= 8e-6 for edge ratios up to 5, ~2e-5 for needles and plates up to 40; <= 1e-6 (H)
// and 3e-6 (Jacobian) beyond the switch. Largest just inside the switch radius.
// Points exactly on a face take one side's limit (chosen by the sign of the zero offset); on an
// edge or a corner, distances are floored at 1e-7 |half|, giving a large finite value (the exact
// field diverges logarithmically there). Never NaN for a bar with nonzero volume; a bar with zero
// volume gives 0.
#pragma once
#include "kernels/hd.h"
#include "kernels/magnet_field.h"
#include "kernels/vec.h"

namespace ferro {

namespace bar_detail {

// Far-field switch: r > kBarFarRadius |half| uses the Gauss-Legendre volume quadrature.
constexpr float kBarFarRadius = 5.0f;
constexpr float kFloorRel = 1e-7f;  // distances are floored at kFloorRel |half|

// Point, half edges and magnetization in the bar's local frame, plus the corner offsets
// d[a][0] = x_a - h_a, d[a][1] = x_a + h_a and the corner distances r[i0 + 2 i1 + 4 i2] (index
// i_a picks d[a][i_a]).
struct Local {
  float x[3], h[3], m[3];
  float d[3][2];
  float r[8];
  float hsq;  // |half|^2
};

FERRO_HD inline Local make_local(const BarMagnet& b, Vec3 p) {
  Local l;
  const Vec3 q = p - b.center;
  l.x[0] = dot(b.ex, q);
  l.x[1] = dot(b.ey, q);
  l.x[2] = dot(b.ez, q);
  l.h[0] = fabsf(b.half.x);
  l.h[1] = fabsf(b.half.y);
  l.h[2] = fabsf(b.half.z);
  l.m[0] = dot(b.ex, b.magnetization);
  l.m[1] = dot(b.ey, b.magnetization);
  l.m[2] = dot(b.ez, b.magnetization);
  l.hsq = l.h[0] * l.h[0] + l.h[1] * l.h[1] + l.h[2] * l.h[2];
  return l;
}

FERRO_HD inline void corners(Local& l, float floor_len) {
  for (int a = 0; a < 3; ++a) {
    l.d[a][0] = l.x[a] - l.h[a];
    l.d[a][1] = l.x[a] + l.h[a];
  }
  for (int n = 0; n < 8; ++n) {
    const float u = l.d[0][n & 1], v = l.d[1][(n >> 1) & 1], w = l.d[2][(n >> 2) & 1];
    l.r[n] = fmaxf(sqrtf(u * u + v * v + w * w), floor_len);
  }
}

FERRO_HD inline bool is_far(const Local& l) {
  const float r2 = l.x[0] * l.x[0] + l.x[1] * l.x[1] + l.x[2] * l.x[2];
  return r2 > kBarFarRadius * kBarFarRadius * l.hsq;
}

// Signed solid angle (> 0 for t > 0) of the face of axis c (edges along a and b) at offset
// t = d[c][k] of the point from its plane.
FERRO_HD inline float face_solid_angle(const Local& l, int a, int b, int c, int k) {
  const float t = l.d[c][k], t2 = t * t;
  const float u0 = l.d[a][0], u1 = l.d[a][1], v0 = l.d[b][0], v1 = l.d[b][1];
  const int kc = k << c;
  const float r00 = l.r[kc], r10 = l.r[kc + (1 << a)], r01 = l.r[kc + (1 << b)],
              r11 = l.r[kc + (1 << a) + (1 << b)];
  // Triangles (00, 10, 11) and (00, 11, 01): tan(Omega/2) = N / D with
  // D = r1 r2 r3 + (r1.r2) r3 + (r1.r3) r2 + (r2.r3) r1.
  const float d00_10 = u0 * u1 + v0 * v0 + t2, d00_11 = u0 * u1 + v0 * v1 + t2,
              d10_11 = u1 * u1 + v0 * v1 + t2, d00_01 = u0 * u0 + v0 * v1 + t2,
              d11_01 = u1 * u0 + v1 * v1 + t2;
  const float n = 4.0f * l.h[a] * l.h[b] * t;
  const float p1 = r00 * r10 * r11, p2 = r00 * r11 * r01;
  const float den1 = p1 + d00_10 * r11 + d00_11 * r10 + d10_11 * r00;
  const float den2 = p2 + d00_11 * r01 + d00_01 * r11 + d11_01 * r00;
  // D's rounding is ~ eps r1 r2 r3: where that is large against |(N, D)| (the point close to the
  // plane next to the diagonal, each triangle near pi) the corner form is accurate instead.
  if (n * n + den1 * den1 >= 0.0625f * p1 * p1 && n * n + den2 * den2 >= 0.0625f * p2 * p2)
    return 2.0f * (atan2f(n, den1) + atan2f(n, den2));
  const float at = fabsf(t), sg = t < 0.0f ? -1.0f : 1.0f;
  return sg * (atan2f(u0 * v0, at * r00) + atan2f(u1 * v1, at * r11) - atan2f(u1 * v0, at * r10) -
               atan2f(u0 * v1, at * r01));
}

// lambda = int_{t0}^{t1} dt / sqrt(rho^2 + t^2) along one edge of length t1 - t0 = 2 hc (r0, r1
// the distances of its ends, rho >= floor the distance to its line) = asinh(t1/rho) -
// asinh(t0/rho) without cancellation: for an edge beyond the point's plane one log1p of the
// ratio (t1 + r1)/(t0 + r0) (or of its mirror, so no ln(v + R) with v < 0); for an edge across
// it asinh(t1/rho) + asinh(-t0/rho), both >= 0.
FERRO_HD inline float edge_lambda(float rho, float t0, float t1, float r0, float r1, float hc) {
  if (t0 >= 0.0f) return log1pf(2.0f * hc * (1.0f + (t0 + t1) / (r0 + r1)) / (t0 + r0));
  if (t1 <= 0.0f) return log1pf(2.0f * hc * (1.0f - (t0 + t1) / (r0 + r1)) / (r1 - t1));
  return log1pf(t1 * (1.0f + t1 / (r1 + rho)) / rho) + log1pf(-t0 * (1.0f - t0 / (r0 + rho)) / rho);
}

// Q+ = ln[(tau + R00)(tau + R11) / ((tau + R01)(tau + R10))] at face level k for tau = +-t >= 0:
// the second difference of ln(tau + R) over the 4 edges along c (index ij: corner offsets along
// a, b). Numerator minus denominator is exactly dudv B, dudv = (U0^2 - U1^2)(V1^2 - V0^2) =
// -16 h_a h_b x_a x_b, B > 0 a sum of positive terms (differences of R as differences of
// squares), so the ratio's distance from 1 comes without cancellation.
struct QTerms {
  float r00, r10, r01, r11, sa0, sa1, sb0, sb1, s1, s2, s3, bsum, e1, e2, f;
};
FERRO_HD inline QTerms q_terms(const Local& l, int a, int b, int c, int k, float tau) {
  QTerms q;
  const int kc = k << c;
  q.r00 = l.r[kc];
  q.r10 = l.r[kc + (1 << a)];
  q.r01 = l.r[kc + (1 << b)];
  q.r11 = l.r[kc + (1 << a) + (1 << b)];
  q.sa0 = q.r10 + q.r00;
  q.sa1 = q.r11 + q.r01;
  q.sb0 = q.r00 + q.r01;
  q.sb1 = q.r10 + q.r11;
  q.s1 = 1.0f / q.sa0 + 1.0f / q.sa1;
  q.s2 = 1.0f / (q.sb0 * q.sb1);
  q.s3 = 1.0f / (q.r00 * q.r11 + q.r01 * q.r10);
  q.bsum = tau * q.s1 * q.s2 + q.s3;
  q.e1 = tau + q.r01;
  q.e2 = tau + q.r10;
  q.f = (tau + q.r00) * (tau + q.r11);
  return q;
}
FERRO_HD inline float corner_log_q(const Local& l, int a, int b, int c, int k, float tau,
                                   float dudv) {
  const QTerms q = q_terms(l, a, b, c, k, tau);
  return log1pf(dudv * q.bsum / (q.e1 * q.e2));
}

// Its derivatives along the local axes a, b, c into dq[0..2] (tau = s t_k, s = +-1), from the
// same factored form: with 1 + eps = F/E, dQ = (d(dudv) B + dudv dB - eps dE) / F.
FERRO_HD inline void corner_log_q_grad(const Local& l, int a, int b, int c, int k, float s,
                                       float dudv, float dudv_a, float dudv_b, float dq[3]) {
  const float t = l.d[c][k], tau = s * t;
  const QTerms q = q_terms(l, a, b, c, k, tau);
  const float u0 = l.d[a][0], u1 = l.d[a][1], v0 = l.d[b][0], v1 = l.d[b][1];
  const float eps = dudv * q.bsum / (q.e1 * q.e2);
  for (int dir = 0; dir < 3; ++dir) {
    // d R_ij along the direction (R_ij^2 = U_i^2 + V_j^2 + t^2), d tau, d(dudv)
    const float w00 = dir == 0 ? u0 : (dir == 1 ? v0 : t),
                w10 = dir == 0 ? u1 : (dir == 1 ? v0 : t),
                w01 = dir == 0 ? u0 : (dir == 1 ? v1 : t),
                w11 = dir == 0 ? u1 : (dir == 1 ? v1 : t);
    const float d00 = w00 / q.r00, d10 = w10 / q.r10, d01 = w01 / q.r01, d11 = w11 / q.r11;
    const float dtau = dir == 2 ? s : 0.0f, dp = dir == 0 ? dudv_a : (dir == 1 ? dudv_b : 0.0f);
    const float ds1 = -(d10 + d00) / (q.sa0 * q.sa0) - (d11 + d01) / (q.sa1 * q.sa1);
    const float ds2 = -q.s2 * ((d00 + d01) / q.sb0 + (d10 + d11) / q.sb1);
    const float ds3 = -q.s3 * q.s3 * (d00 * q.r11 + q.r00 * d11 + d01 * q.r10 + q.r01 * d10);
    const float db = dtau * q.s1 * q.s2 + tau * (ds1 * q.s2 + q.s1 * ds2) + ds3;
    const float de = (dtau + d01) * q.e2 + q.e1 * (dtau + d10);
    dq[dir] = (dp * q.bsum + dudv * db - eps * de) / q.f;
  }
}

// The same at tau = 0 with R replaced by rho (distance to each edge's line, rho^2 floored):
// Q_rho = ln[rho00^2 rho11^2 / (rho01^2 rho10^2)], independent of x_c; diverges only on an edge.
// Value, and derivatives along a and b into dq[0..1] when dq is not null.
FERRO_HD inline float edge_log_q(const Local& l, int a, int b, float dudv, float dudv_a,
                                 float dudv_b, float floor2, float* dq) {
  const float u0 = l.d[a][0], u1 = l.d[a][1], v0 = l.d[b][0], v1 = l.d[b][1];
  const float p00 = fmaxf(u0 * u0 + v0 * v0, floor2), p11 = fmaxf(u1 * u1 + v1 * v1, floor2),
              p01 = fmaxf(u0 * u0 + v1 * v1, floor2), p10 = fmaxf(u1 * u1 + v0 * v0, floor2);
  const float e = dudv / (p01 * p10);
  if (fabsf(e) < 0.5f) {
    if (dq) {  // dQ = (d(dudv) - e d(p01 p10)) / (p00 p11)
      const float g = 1.0f / (p00 * p11);
      dq[0] = (dudv_a - e * 2.0f * (u0 * p10 + u1 * p01)) * g;
      dq[1] = (dudv_b - e * 2.0f * (v1 * p10 + v0 * p01)) * g;
    }
    return log1pf(e);
  }
  if (dq) {
    dq[0] = 2.0f * (u0 / p00 + u1 / p11 - u0 / p01 - u1 / p10);
    dq[1] = 2.0f * (v0 / p00 + v1 / p11 - v1 / p01 - v0 / p10);
  }
  return logf(p00 / p01) + logf(p11 / p10);
}

// T_ab from the 4 edges along c, two ways that lose precision in different places:
//  - lambda form, sum (-1)^(i+j) lambda_ij: exact along c, cancels across the edges (a, b);
//  - Q form, -sum_k (-1)^k Q(t_k): exact across the edges, cancels along c. Both faces on one
//    side of the point: s (Q+(s t1) - Q+(s t0)) with s the side (the rho parts of t < 0 cancel);
//    between them: Q+(-t0) + Q+(t1) - Q_rho.
// Returns the one with the smaller sum of absolute terms (the smaller rounding bound); *lambda
// says which, for bar_field_gradient to differentiate the same one.
FERRO_HD inline float edge_family(const Local& l, int a, int b, int c, float floor_len,
                                  bool* lambda) {
  const float t0 = l.d[c][0], t1 = l.d[c][1];
  const float dudv = -16.0f * l.h[a] * l.h[b] * l.x[a] * l.x[b];
  float q, qabs;
  if (t0 >= 0.0f || t1 <= 0.0f) {
    const float s = t0 >= 0.0f ? 1.0f : -1.0f;
    const float q0 = corner_log_q(l, a, b, c, 0, s * t0, dudv),
                q1 = corner_log_q(l, a, b, c, 1, s * t1, dudv);
    q = s * (q1 - q0);
    qabs = fabsf(q0) + fabsf(q1);
  } else {
    const float q0 = corner_log_q(l, a, b, c, 0, -t0, dudv),
                q1 = corner_log_q(l, a, b, c, 1, t1, dudv),
                qr = edge_log_q(l, a, b, dudv, 0.0f, 0.0f, floor_len * floor_len, nullptr);
    q = q0 + q1 - qr;
    qabs = fabsf(q0) + fabsf(q1) + fabsf(qr);
  }
  float sl = 0.0f, sa = 0.0f;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const float u = l.d[a][i], v = l.d[b][j];
      const float rho = fmaxf(sqrtf(u * u + v * v), floor_len);
      const int n = (i << a) + (j << b);
      const float e = edge_lambda(rho, t0, t1, l.r[n], l.r[n + (1 << c)], l.h[c]);
      sl += ((i + j) & 1) ? -e : e;
      sa += e;
    }
  *lambda = sa < qabs;
  return *lambda ? sl : q;
}

// Axis with the smallest half edge (its T_cc comes from Laplace Phi).
FERRO_HD inline int thinnest_axis(const Local& l) {
  return (l.h[0] <= l.h[1] && l.h[0] <= l.h[2]) ? 0 : (l.h[1] <= l.h[2] ? 1 : 2);
}

// K with d lambda/du = -u K, d lambda/dv = -v K: K = (t1/R1 - t0/R0) / rho^2.
FERRO_HD inline float edge_k(float rho2, float t0, float t1, float r0, float r1) {
  if (t0 >= 0.0f ||
      t1 <= 0.0f)  // same sign: rho^2 cancels, (t1^2 - t0^2) / (R0 R1 (t1 R0 + t0 R1))
    return (t1 - t0) * (t1 + t0) / (r0 * r1 * (t1 * r0 + t0 * r1));
  return (t1 / r1 - t0 / r0) / rho2;
}

FERRO_HD inline Vec3 to_world(const BarMagnet& b, const float v[3]) {
  return v[0] * b.ex + v[1] * b.ey + v[2] * b.ez;
}

// Q g Q^T with Q's columns the local axes.
FERRO_HD inline Mat3 to_world(const BarMagnet& b, const float g[3][3]) {
  const Vec3 e[3] = {b.ex, b.ey, b.ez};
  float q[3][3];  // q[i][a]: world component i of local axis a
  for (int a = 0; a < 3; ++a) {
    q[0][a] = e[a].x;
    q[1][a] = e[a].y;
    q[2][a] = e[a].z;
  }
  float t[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t[i][j] = q[i][0] * g[0][j] + q[i][1] * g[1][j] + q[i][2] * g[2][j];
  Mat3 w;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      w.m[i][j] = t[i][0] * q[j][0] + t[i][1] * q[j][1] + t[i][2] * q[j][2];
  return w;
}

// n-point Gauss-Legendre rules on [-1, 1], n = 3 or 4, weights halved (they sum to 1).
FERRO_HD inline float gl_node(int n, int i) {
  if (n == 3) return i == 0 ? -0.774596669f : (i == 1 ? 0.0f : 0.774596669f);
  return i == 0 ? -0.861136312f : (i == 1 ? -0.339981044f : (i == 2 ? 0.339981044f : 0.861136312f));
}
FERRO_HD inline float gl_weight(int n, int i) {
  if (n == 3) return i == 1 ? 0.444444444f : 0.277777778f;
  return (i == 0 || i == 3) ? 0.173927423f : 0.326072577f;
}

// Far field in the local frame: H (gradient false, into h) or its Jacobian (gradient true, into
// g) of the point dipoles M V w at the nodes of the n^3-point rule: n = 4 (64 nodes, truncation
// ~(|half|/r)^8) from kBarFarRadius |half|, n = 3 (27 nodes, ~(|half|/r)^6) from 2 kBarFarRadius.
FERRO_HD inline void far_field(const Local& l, bool gradient, float h[3], float g[3][3]) {
  const float r2c = l.x[0] * l.x[0] + l.x[1] * l.x[1] + l.x[2] * l.x[2];
  const int nq = r2c > 4.0f * kBarFarRadius * kBarFarRadius * l.hsq ? 3 : 4;
  const float vol = 8.0f * l.h[0] * l.h[1] * l.h[2] * kInvFourPi;
  float s0 = 0.0f, sr[3] = {0.0f, 0.0f, 0.0f}, srr[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (int i = 0; i < 3; ++i) h[i] = 0.0f;
  for (int n = 0; n < nq * nq * nq; ++n) {
    const int i0 = n % nq, i1 = (n / nq) % nq, i2 = n / (nq * nq);
    const float w = vol * gl_weight(nq, i0) * gl_weight(nq, i1) * gl_weight(nq, i2);
    const float r[3] = {l.x[0] - gl_node(nq, i0) * l.h[0], l.x[1] - gl_node(nq, i1) * l.h[1],
                        l.x[2] - gl_node(nq, i2) * l.h[2]};
    const float inv_r2 = 1.0f / (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const float inv_r3 = inv_r2 * sqrtf(inv_r2);
    const float mr = l.m[0] * r[0] + l.m[1] * r[1] + l.m[2] * r[2];
    if (!gradient) {
      const float c = w * inv_r3;
      for (int i = 0; i < 3; ++i) h[i] += c * (3.0f * mr * inv_r2 * r[i] - l.m[i]);
    } else {
      // 3 w / r^5 [(m.r) delta_ij + m_i r_j + m_j r_i - 5 (m.r) r_i r_j / r^2], summed by parts
      const float c = 3.0f * w * inv_r3 * inv_r2, c5 = 5.0f * c * mr * inv_r2;
      s0 += c * mr;
      for (int i = 0; i < 3; ++i) {
        sr[i] += c * r[i];
        for (int j = 0; j <= i; ++j) srr[i][j] += c5 * r[i] * r[j];
      }
    }
  }
  if (gradient)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        g[i][j] = (i == j ? s0 : 0.0f) + l.m[i] * sr[j] + l.m[j] * sr[i] -
                  (j <= i ? srr[i][j] : srr[j][i]);
}

// H in the world frame (bar_field).
FERRO_HD inline Vec3 field(const BarMagnet& b, Vec3 x) {
  Local l = make_local(b, x);
  float h[3];
  if (l.h[0] * l.h[1] * l.h[2] == 0.0f) return make_vec3(0, 0, 0);
  if (is_far(l)) {
    float unused[3][3];
    far_field(l, false, h, unused);
    return to_world(b, h);
  }
  const float floor_len = kFloorRel * sqrtf(l.hsq);
  corners(l, floor_len);
  float t[3][3];  // T_ik = d_i d_k Phi
  const int cn = thinnest_axis(l);
  for (int c = 0; c < 3; ++c) {
    const int a = (c + 1) % 3, bb = (c + 2) % 3;
    if (c != cn) t[c][c] = face_solid_angle(l, a, bb, c, 0) - face_solid_angle(l, a, bb, c, 1);
    bool unused;
    t[a][bb] = t[bb][a] = edge_family(l, a, bb, c, floor_len, &unused);
  }
  const bool inside = fabsf(l.x[0]) < l.h[0] && fabsf(l.x[1]) < l.h[1] && fabsf(l.x[2]) < l.h[2];
  const int c1 = (cn + 1) % 3, c2 = (cn + 2) % 3;
  t[cn][cn] = (inside ? -kFourPi : 0.0f) - t[c1][c1] - t[c2][c2];
  for (int i = 0; i < 3; ++i)
    h[i] = kInvFourPi * (t[i][0] * l.m[0] + t[i][1] * l.m[1] + t[i][2] * l.m[2]);
  return to_world(b, h);
}

// dH_i/dx_j in the world frame (bar_field_gradient).
FERRO_HD inline Mat3 gradient(const BarMagnet& b, Vec3 x) {
  Local l = make_local(b, x);
  float g[3][3];
  if (l.h[0] * l.h[1] * l.h[2] == 0.0f) {
    Mat3 z{};
    return z;
  }
  if (is_far(l)) {
    float unused[3];
    far_field(l, true, unused, g);
    return to_world(b, g);
  }
  const float floor_len = kFloorRel * sqrtf(l.hsq);
  corners(l, floor_len);
  // p2[a][b] = d_a d_a d_b Phi (a != b), pc[c] = d_0 d_1 d_2 Phi: the derivatives along a, b, c
  // of T_ab from the edges along c, in the form edge_family picks.
  float p2[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, pc[3];
  for (int c = 0; c < 3; ++c) {
    const int a = (c + 1) % 3, bb = (c + 2) % 3;
    const float t0 = l.d[c][0], t1 = l.d[c][1];
    const float hab = -16.0f * l.h[a] * l.h[bb];
    const float dudv = hab * l.x[a] * l.x[bb], dudv_a = hab * l.x[bb], dudv_b = hab * l.x[a];
    float g0[3], g1[3], d[3];
    bool lambda;
    edge_family(l, a, bb, c, floor_len, &lambda);
    if (!lambda && (t0 >= 0.0f || t1 <= 0.0f)) {
      const float s = t0 >= 0.0f ? 1.0f : -1.0f;  // T_ab = s (Q+(s t1) - Q+(s t0))
      corner_log_q_grad(l, a, bb, c, 0, s, dudv, dudv_a, dudv_b, g0);
      corner_log_q_grad(l, a, bb, c, 1, s, dudv, dudv_a, dudv_b, g1);
      for (int i = 0; i < 3; ++i) d[i] = s * (g1[i] - g0[i]);
    } else if (!lambda) {  // T_ab = Q+(-t0) + Q+(t1) - Q_rho
      float gr[2];
      corner_log_q_grad(l, a, bb, c, 0, -1.0f, dudv, dudv_a, dudv_b, g0);
      corner_log_q_grad(l, a, bb, c, 1, 1.0f, dudv, dudv_a, dudv_b, g1);
      edge_log_q(l, a, bb, dudv, dudv_a, dudv_b, floor_len * floor_len, gr);
      d[0] = g0[0] + g1[0] - gr[0];
      d[1] = g0[1] + g1[1] - gr[1];
      d[2] = g0[2] + g1[2];
    } else {  // lambda sum: d lambda/du = -u K, d lambda/dv = -v K, d lambda/dt = 1/R1 - 1/R0
      d[0] = d[1] = d[2] = 0.0f;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          const float u = l.d[a][i], v = l.d[bb][j];
          const float rho2 = fmaxf(u * u + v * v, floor_len * floor_len);
          const int n = (i << a) + (j << bb);
          const float r0 = l.r[n], r1 = l.r[n + (1 << c)];
          const float k = edge_k(rho2, t0, t1, r0, r1);
          const float s = ((i + j) & 1) ? -1.0f : 1.0f;
          d[0] -= s * u * k;
          d[1] -= s * v * k;
          d[2] -= s * 2.0f * l.h[c] * (t0 + t1) / (r0 * r1 * (r0 + r1));
        }
    }
    p2[a][bb] = d[0];  // d_a T_ab = d_a d_a d_b Phi
    p2[bb][a] = d[1];  // d_b T_ab
    pc[c] = d[2];      // d_c T_ab
  }
  // d_0 d_1 d_2 Phi from the edges along the longest axis (its Q form cancels least, ~ r/h_c).
  const int cl = (l.h[0] >= l.h[1] && l.h[0] >= l.h[2]) ? 0 : (l.h[1] >= l.h[2] ? 1 : 2);
  float p[3][3][3];
  for (int a = 0; a < 3; ++a) {
    const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
    p[a][a][a] = -(p2[b1][a] + p2[b2][a]);  // Laplace Phi is constant off the surfaces
    p[a][a][b1] = p[a][b1][a] = p[b1][a][a] = p2[a][b1];
    p[a][a][b2] = p[a][b2][a] = p[b2][a][a] = p2[a][b2];
  }
  p[0][1][2] = p[0][2][1] = p[1][0][2] = p[1][2][0] = p[2][0][1] = p[2][1][0] = pc[cl];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      g[i][j] = kInvFourPi * (p[i][j][0] * l.m[0] + p[i][j][1] * l.m[1] + p[i][j][2] * l.m[2]);
  return to_world(b, g);
}

}  // namespace bar_detail

// H (A/m) at x: the bar's external field outside, its demagnetizing field inside.
FERRO_HD inline Vec3 bar_field(const BarMagnet& b, Vec3 x) { return bar_detail::field(b, x); }

// dH_i/dx_j (A/m^2) at x, world frame (g.m[i][j]): symmetric and traceless.
FERRO_HD inline Mat3 bar_field_gradient(const BarMagnet& b, Vec3 x) {
  return bar_detail::gradient(b, x);
}

}  // namespace ferro
