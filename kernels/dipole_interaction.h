// Magnetic interaction of magnetized fluid particles (paper Eq. A4 and A5), SI units.
//
// Each particle carries a moment m = V M (A m^2). Treating it as a point dipole makes the
// all-pairs system singular at short range and its sum does not converge to continuum
// magnetostatics. We read A4 as the field of a *smoothed* magnetization instead: particle j's
// magnetization is spread with the Wendland C2 kernel W (support H, the SPH support), so
// M_s(x) = sum_j m_j W(x - x_j), and H_i is the exact magnetostatic field of M_s at x_i
// (the same idea as Huang, Hädrich & Michels 2019, "On the accurate large-scale simulation of
// ferrofluids"). With Q(r) the fraction of W inside radius r (Gauss's law) the field of one
// smoothed dipole at offset d (|d| = r) is
//     H = a(r) m + b(r) (d.m) d,   a = -Q/(4 pi r^3),   b = (3 Q/(4 pi r^3) - W(r)) / r^2,
// which is the point-dipole field beyond H and finite inside; at d = 0 it is the particle's
// own demagnetizing field -W(0)/3 m. Because the Wendland C2 kernel is positive definite in
// 3-D (its Fourier transform is positive), the interaction matrix K is negative semidefinite
// for any particle positions, so the system (1/(chi V) - K) m = H_ext is symmetric positive
// definite: conjugate gradients, damped Jacobi and Gauss-Seidel all converge for any chi.
//
// Polynomials in x = r/H (derived from W = 21/(2 pi H^3) (1-x)^4 (1+4x)):
//     a = -P(x)/(4 pi H^3),  P = 14 - 84 x^2 + 140 x^3 - 90 x^4 + 21 x^5   (P(1) = 1)
//     b =  R(x)/(4 pi H^5),  R = 168 - 420 x + 360 x^2 - 105 x^3          (R(1) = 3)
// and P' = -x R, so grad a = b d (the field is curl-free).
//
// The all-pairs sweep evaluates point dipoles (cheap, few instructions a pair); a correction
// over SPH neighbours (r < H) replaces them by the smoothed field and adds the self term.
#pragma once
#include "kernels/hd.h"
#include "kernels/magnet_field.h"
#include "kernels/vec.h"

namespace ferro {

constexpr float kMu0 = 1.25663706e-6f;  // vacuum permeability, N/A^2

// rsqrt that maps to the GPU's hardware reciprocal square root.
FERRO_HD inline float fast_rsqrt(float x) {
#if FERRO_ON_DEVICE
  return rsqrtf(x);
#else
  return 1.0f / sqrtf(x);
#endif
}

struct DipoleKernel {
  float H = 1;  // support radius, m (the SPH support)
  static DipoleKernel make(float support) { return DipoleKernel{support}; }
  // Self (demagnetizing) coefficient: H_self = self() m, i.e. -W(0)/3.
  FERRO_HD float self() const { return -14.0f / (kFourPi * H * H * H); }
};

// Smoothed-dipole coefficients a, b at distance r (see top). r may be 0 (b is then unused).
FERRO_HD inline void smoothed_coeffs(const DipoleKernel& k, float r, float& a, float& b) {
  if (r >= k.H) {
    const float ir = 1.0f / r, ir2 = ir * ir, ir3 = ir2 * ir;
    a = -ir3 / kFourPi;
    b = 3.0f * ir3 * ir2 / kFourPi;
    return;
  }
  const float x = r / k.H, iH = 1.0f / k.H, iH3 = iH * iH * iH;
  const float P = 14.0f + x * x * (-84.0f + x * (140.0f + x * (-90.0f + 21.0f * x)));
  const float R = 168.0f + x * (-420.0f + x * (360.0f - 105.0f * x));
  a = -P * iH3 / kFourPi;
  b = R * iH3 * iH * iH / kFourPi;
}

// Field (A/m) at offset d (target minus source) of one smoothed dipole m; d = 0 gives the
// self field.
FERRO_HD inline Vec3 smoothed_dipole_field(const DipoleKernel& k, Vec3 d, Vec3 m) {
  float a, b;
  smoothed_coeffs(k, norm(d), a, b);
  return a * m + (b * dot(d, m)) * d;
}

// Correction that turns the point-dipole field at offset d (0 < r < H) into the smoothed one.
FERRO_HD inline Vec3 near_field_correction(const DipoleKernel& k, Vec3 d, float r2, Vec3 m) {
  const float r = sqrtf(r2);
  float a, b;
  smoothed_coeffs(k, r, a, b);
  const float ir2 = 1.0f / r2, ir3 = ir2 / r;
  a += ir3 / kFourPi;
  b -= 3.0f * ir3 * ir2 / kFourPi;
  return a * m + (b * dot(d, m)) * d;
}

// Force (N) on moment mi at offset d from moment mj of the smoothed field:
// mu0 grad_d (mi . H_j(d)) = mu0 [b (mi.mj) d + c (mi.d)(mj.d) d + b ((mj.d) mi + (mi.d) mj)]
// with c = b'(r)/r = R'(x)/(4 pi H^7 x). It is odd in d, so pair forces cancel (momentum is
// conserved).
FERRO_HD inline void smoothed_force_coeffs(const DipoleKernel& k, float r, float& b, float& c) {
  if (r >= k.H) {
    const float ir = 1.0f / r, ir2 = ir * ir, ir5 = ir2 * ir2 * ir;
    b = 3.0f * ir5 / kFourPi;
    c = -15.0f * ir5 * ir2 / kFourPi;
    return;
  }
  const float x = r / k.H, iH = 1.0f / k.H, iH2 = iH * iH, iH5 = iH2 * iH2 * iH;
  b = (168.0f + x * (-420.0f + x * (360.0f - 105.0f * x))) * iH5 / kFourPi;
  // R'(x)/x with R' = -420 + 720 x - 315 x^2; (mi.d)(mj.d) ~ r^2 keeps the product finite.
  c = (-420.0f + x * (720.0f - 315.0f * x)) / (x > 1e-6f ? x : 1e-6f) * iH5 * iH2 / kFourPi;
}

FERRO_HD inline Vec3 dipole_pair_force(float b, float c, Vec3 d, Vec3 mi, Vec3 mj) {
  const float mid = dot(mi, d), mjd = dot(mj, d);
  return kMu0 * ((b * dot(mi, mj) + c * mid * mjd) * d + (b * mjd) * mi + (b * mid) * mj);
}

FERRO_HD inline Vec3 smoothed_pair_force(const DipoleKernel& k, Vec3 d, Vec3 mi, Vec3 mj) {
  float b, c;
  smoothed_force_coeffs(k, norm(d), b, c);
  return dipole_pair_force(b, c, d, mi, mj);
}

// ---- The all-pairs sweeps' per-pair work (point dipoles; kernels/all_pairs.h runs them) ----

// Source of a sweep: a position and a moment, 32 bytes so the GPU loads it in two 16-byte
// shared-memory reads.
struct alignas(16) DipoleSource {
  float x, y, z, pad0;
  float mx, my, mz, pad1;
};

// Field sweep: accumulates A = sum m/r^3 and B = sum (m.d) d / r^5; H = (3 B - A)/(4 pi).
// 20 instructions a pair. Safe = the source may sit on the target (the self pair).
struct FieldAcc {
  float ax = 0, ay = 0, az = 0, bx = 0, by = 0, bz = 0;
};
template <bool Safe>
FERRO_HD FERRO_INLINE void field_pair(float xi, float yi, float zi, const DipoleSource& s,
                                      FieldAcc& acc) {
  const float dx = xi - s.x, dy = yi - s.y, dz = zi - s.z;
  const float r2 = dx * dx + dy * dy + dz * dz;
  float ir = fast_rsqrt(r2);
  if (Safe) ir = r2 > 0.0f ? ir : 0.0f;
  const float ir2 = ir * ir, ir3 = ir2 * ir;
  const float md = s.mx * dx + s.my * dy + s.mz * dz;
  const float t = md * ir2 * ir3;
  acc.ax += ir3 * s.mx;
  acc.ay += ir3 * s.my;
  acc.az += ir3 * s.mz;
  acc.bx += t * dx;
  acc.by += t * dy;
  acc.bz += t * dz;
}
FERRO_HD inline Vec3 field_result(const FieldAcc& a) {
  return (1.0f / kFourPi) * Vec3{3.0f * a.bx - a.ax, 3.0f * a.by - a.ay, 3.0f * a.bz - a.az};
}

// Force sweep on target (xi, mi): sum over sources of
// (1/r^5) [(mi.mj) d + (mj.d) mi + (mi.d) mj - 5 (mi.d)(mj.d) d / r^2], times 3 mu0/(4 pi).
struct ForceAcc {
  float fx = 0, fy = 0, fz = 0;
};
template <bool Safe>
FERRO_HD FERRO_INLINE void force_pair(float xi, float yi, float zi, float mix, float miy, float miz,
                                      const DipoleSource& s, ForceAcc& acc) {
  const float dx = xi - s.x, dy = yi - s.y, dz = zi - s.z;
  const float r2 = dx * dx + dy * dy + dz * dz;
  float ir = fast_rsqrt(r2);
  if (Safe) ir = r2 > 0.0f ? ir : 0.0f;
  const float ir2 = ir * ir, ir5 = ir2 * ir2 * ir;
  const float mid = mix * dx + miy * dy + miz * dz;
  const float mjd = s.mx * dx + s.my * dy + s.mz * dz;
  const float mm = mix * s.mx + miy * s.my + miz * s.mz;
  const float cd = (mm - 5.0f * mid * mjd * ir2) * ir5;
  const float ci = mjd * ir5, cj = mid * ir5;
  acc.fx += cd * dx + ci * mix + cj * s.mx;
  acc.fy += cd * dy + ci * miy + cj * s.my;
  acc.fz += cd * dz + ci * miz + cj * s.mz;
}
FERRO_HD inline Vec3 force_result(const ForceAcc& a) {
  return (3.0f * kMu0 / kFourPi) * Vec3{a.fx, a.fy, a.fz};
}

}  // namespace ferro
