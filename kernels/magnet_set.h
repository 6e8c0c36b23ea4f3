// The external magnets of a scene at one instant, as one plain struct that kernels take by
// value: their summed field H (A/m), its Jacobian, and the magnets' solid bodies.
#pragma once
#include "kernels/hd.h"
#include "kernels/magnet_bar.h"
#include "kernels/magnet_field.h"
#include "kernels/vec.h"

namespace ferro {

enum class MagnetKind : int { Dipole = 0, Bar = 1, Uniform = 2 };

struct Magnet {
  MagnetKind kind = MagnetKind::Dipole;
  DipoleMagnet dipole;    // kind Dipole
  BarMagnet bar;          // kind Bar
  Vec3 uniform{0, 0, 0};  // kind Uniform: H, A/m (a Helmholtz-coil field)
};

constexpr int kMaxMagnets = 16;

struct MagnetSet {
  int n = 0;
  Magnet m[kMaxMagnets];
};

// A scene of one bar magnet: centre and half-extents (m), magnetization (A/m).
inline MagnetSet single_bar(Vec3 center, Vec3 half, Vec3 magnetization) {
  MagnetSet s;
  s.n = 1;
  s.m[0].kind = MagnetKind::Bar;
  s.m[0].bar.center = center;
  s.m[0].bar.half = half;
  s.m[0].bar.magnetization = magnetization;
  return s;
}

FERRO_HD inline Vec3 magnet_field(const Magnet& g, Vec3 x) {
  switch (g.kind) {
    case MagnetKind::Dipole:
      return dipole_field(g.dipole, x);
    case MagnetKind::Bar:
      return bar_field(g.bar, x);
    default:
      return g.uniform;
  }
}

FERRO_HD inline Mat3 magnet_field_gradient(const Magnet& g, Vec3 x) {
  switch (g.kind) {
    case MagnetKind::Dipole:
      return dipole_field_gradient(g.dipole, x);
    case MagnetKind::Bar:
      return bar_field_gradient(g.bar, x);
    default:
      return Mat3{};
  }
}

// Sum of every magnet's field (A/m) at x.
FERRO_HD inline Vec3 external_field(const MagnetSet& s, Vec3 x) {
  Vec3 h{0, 0, 0};
  for (int k = 0; k < s.n; ++k) h += magnet_field(s.m[k], x);
  return h;
}

FERRO_HD inline Mat3 external_field_gradient(const MagnetSet& s, Vec3 x) {
  Mat3 g{};
  for (int k = 0; k < s.n; ++k) {
    const Mat3 gk = magnet_field_gradient(s.m[k], x);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) g.m[i][j] += gk.m[i][j];
  }
  return g;
}

FERRO_HD inline Vec3 mul(const Mat3& g, Vec3 v) {
  return Vec3{g.m[0][0] * v.x + g.m[0][1] * v.y + g.m[0][2] * v.z,
              g.m[1][0] * v.x + g.m[1][1] * v.y + g.m[1][2] * v.z,
              g.m[2][0] * v.x + g.m[2][1] * v.y + g.m[2][2] * v.z};
}

// Signed distance (m) from x to a magnet's solid body: negative inside. A point dipole
// (radius 0) and a uniform field have no body (+huge).
FERRO_HD inline float body_distance(const Magnet& g, Vec3 x) {
  if (g.kind == MagnetKind::Dipole && g.dipole.radius > 0.0f)
    return norm(x - g.dipole.position) - g.dipole.radius;
  if (g.kind == MagnetKind::Bar) {
    const Vec3 r = x - g.bar.center;
    const float q[3] = {fabsf(dot(r, g.bar.ex)) - g.bar.half.x,
                        fabsf(dot(r, g.bar.ey)) - g.bar.half.y,
                        fabsf(dot(r, g.bar.ez)) - g.bar.half.z};
    float out2 = 0.0f, inside = -3.0e38f;
    for (int k = 0; k < 3; ++k) {
      if (q[k] > 0.0f) out2 += q[k] * q[k];
      inside = q[k] > inside ? q[k] : inside;
    }
    return out2 > 0.0f ? sqrtf(out2) : inside;
  }
  return 3.0e38f;
}

// Outward unit normal of a body at x (the gradient of body_distance), for contact forces.
FERRO_HD inline Vec3 body_normal(const Magnet& g, Vec3 x) {
  const float e = 1e-6f;
  if (g.kind == MagnetKind::Dipole) {
    const Vec3 r = x - g.dipole.position;
    const float l = norm(r);
    return l > e ? (1.0f / l) * r : Vec3{0, 0, 1};
  }
  const Vec3 r = x - g.bar.center;
  const float u[3] = {dot(r, g.bar.ex), dot(r, g.bar.ey), dot(r, g.bar.ez)};
  const float h[3] = {g.bar.half.x, g.bar.half.y, g.bar.half.z};
  const Vec3 ax[3] = {g.bar.ex, g.bar.ey, g.bar.ez};
  float q[3], out2 = 0.0f;
  int best = 0;
  for (int k = 0; k < 3; ++k) {
    q[k] = fabsf(u[k]) - h[k];
    if (q[k] > 0.0f) out2 += q[k] * q[k];
    if (q[k] > q[best]) best = k;
  }
  Vec3 n{0, 0, 0};
  if (out2 > 0.0f) {  // outside: the direction from the nearest point of the box
    for (int k = 0; k < 3; ++k)
      if (q[k] > 0.0f) n += (u[k] > 0.0f ? q[k] : -q[k]) * ax[k];
    return (1.0f / sqrtf(out2)) * n;
  }
  return u[best] >= 0.0f ? ax[best] : -ax[best];  // inside: the nearest face
}

// Whether x lies inside (or within `pad` m of) any magnet body.
FERRO_HD inline bool inside_any_body(const MagnetSet& s, Vec3 x, float pad) {
  for (int k = 0; k < s.n; ++k)
    if (body_distance(s.m[k], x) < pad) return true;
  return false;
}

}  // namespace ferro
