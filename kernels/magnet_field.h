// Fields of external magnets in SI (H in A/m), and their gradients, for both backends.
//  - Dipole of moment m (A m^2) with a spherical body of radius R: outside, the exact field of a
//    uniformly magnetized sphere, H = (3 (m.r^) r^ - m) / (4 pi r^3) (Jackson, Classical
//    Electrodynamics, Eq. 5.56); inside, the sphere's uniform H = -M/3, M = m / (4/3 pi R^3).
//    The paper's Eq. A3 divides by the fluid's permeability mu; H of a source in vacuum does
//    not depend on the medium (mu belongs in B = mu H), so we read A3 without it.
// Gradients are the Jacobian G_ij = dH_i/dx_j (symmetric, traceless outside sources), which the
// Kelvin force mu0 (M . grad) H needs.
#pragma once
#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

struct Mat3 {
  float m[3][3];
};

struct DipoleMagnet {
  Vec3 position{0, 0, 0};  // m
  Vec3 moment{0, 0, 0};    // A m^2
  float radius = 0;        // body radius, m; 0 = a point dipole
};

// Uniformly magnetized cuboid (a bar magnet). Its edges lie along the orthonormal local axes
// ex, ey, ez (ez is the case file's `axis`); `half` holds the half edge lengths along them.
// Field and Jacobian: kernels/magnet_bar.h.
struct BarMagnet {
  Vec3 center{0, 0, 0};  // m
  Vec3 half{0, 0, 0};    // m, half edge lengths along ex, ey, ez
  Vec3 ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
  Vec3 magnetization{0, 0, 0};  // A/m, world frame
};

constexpr float kFourPi = 12.5663706f;
constexpr float kInvFourPi = 0.0795774715f;  // 1 / (4 pi)

// H (A/m) at x.
FERRO_HD inline Vec3 dipole_field(const DipoleMagnet& d, Vec3 x) {
  const Vec3 r = x - d.position;
  const float r2 = norm2(r);
  if (r2 < d.radius * d.radius) {  // inside the body (never for a point dipole)
    const float vol = 4.18879020f * d.radius * d.radius * d.radius;  // 4/3 pi R^3
    return (-1.0f / (3.0f * vol)) * d.moment;
  }
  if (r2 == 0.0f) return Vec3{0, 0, 0};  // the singular centre of a point dipole
  const float inv_r = 1.0f / sqrtf(r2);
  const float inv_r3 = inv_r * inv_r * inv_r;
  const float mr = dot(d.moment, r) * inv_r * inv_r;  // (m.r)/r^2
  return (kInvFourPi * inv_r3) * (3.0f * mr * r - d.moment);
}

// dH_i/dx_j (A/m^2) at x: (3/(4 pi r^5)) [(m.r) delta_ij + m_i r_j + m_j r_i - 5 (m.r) r_i r_j/r^2]
// outside the body, zero inside (uniform field).
FERRO_HD inline Mat3 dipole_field_gradient(const DipoleMagnet& d, Vec3 x) {
  Mat3 g{};
  const Vec3 r = x - d.position;
  const float r2 = norm2(r);
  if (r2 < d.radius * d.radius || r2 == 0.0f) return g;
  const float inv_r2 = 1.0f / r2;
  const float c = 3.0f * kInvFourPi * inv_r2 * inv_r2 * sqrtf(inv_r2);  // 3 / (4 pi r^5)
  const float mr = dot(d.moment, r);
  const float rv[3] = {r.x, r.y, r.z}, mv[3] = {d.moment.x, d.moment.y, d.moment.z};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      g.m[i][j] = c * ((i == j ? mr : 0.0f) + mv[i] * rv[j] + mv[j] * rv[i] -
                       5.0f * mr * rv[i] * rv[j] * inv_r2);
  return g;
}

}  // namespace ferro
