// Spike shape (paper Sec. 3.2, Eq. 3-5; Ishikawa et al. 2013), mapped onto the liquid surface
// around each seed along the field direction.
//   w(u, v) = C0 [cos(k/2 (sqrt3 u + v)) + cos(k/2 (sqrt3 u - v)) + cos(k v)]   (Eq. 3)
//   C0 = beta |H(seed)|                                                         (Eq. 4)
//   k = 4 sqrt3 pi / (3 d_min)                                                  (Eq. 5)
// Eq. 3 is the hexagonal pattern of the Rosensweig instability (Cowley & Rosensweig 1967): its
// peaks lie at distance d_min from each other, its tip is 3 C0. We map it within the
// half-cycle radius R = d_min / 2 and multiply by the taper T = (1 - (r/R)^2)^2, which is 0 with
// zero slope at the rim, so the displaced surface has no step or kink there. With d_min the
// seed's nearest-neighbour distance the discs of neighbouring seeds never overlap.
#pragma once
#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

FERRO_HD inline float spike_wavenumber(float d_min) {
  return 4.0f * 1.7320508f * 3.14159265f / (3.0f * d_min);
}

FERRO_HD inline float spike_height(float C0, float k, float u, float v) {
  const float s3u = 1.7320508f * u;
  return C0 * (cosf(0.5f * k * (s3u + v)) + cosf(0.5f * k * (s3u - v)) + cosf(k * v));
}

FERRO_HD inline float spike_taper(float r, float R) {
  if (r >= R) return 0.0f;
  const float q = 1.0f - (r * r) / (R * R);
  return q * q;
}

// A seed as the mapping sees it: position, unit field direction out of the liquid, unit
// in-plane axis u (toward the nearest other seed), amplitude C0 (m), nearest distance d (m).
struct SpikeSeed {
  Vec3 x{0, 0, 0};
  Vec3 dir{0, 0, 1};
  Vec3 u{1, 0, 0};
  float C0 = 0;
  float d = 0;
};

// Displacement (m, along s.dir) of a surface point p with outward normal n. Points whose
// normal faces away from the field direction (the underside of a layer) are left alone,
// blended over 0 < n . dir < 0.25 so the displacement stays continuous across the mesh.
FERRO_HD inline float spike_displacement(const SpikeSeed& s, Vec3 p, Vec3 n) {
  const float R = 0.5f * s.d;
  const Vec3 r = p - s.x;
  const float axial = dot(r, s.dir);
  if (axial > R || axial < -R) return 0.0f;
  const Vec3 t = r - axial * s.dir;
  const float rr = norm(t);
  if (rr >= R) return 0.0f;
  const float facing = dot(n, s.dir) * 4.0f;
  if (facing <= 0.0f) return 0.0f;
  const float face = facing > 1.0f ? 1.0f : facing;
  const Vec3 vv{s.dir.y * s.u.z - s.dir.z * s.u.y, s.dir.z * s.u.x - s.dir.x * s.u.z,
                s.dir.x * s.u.y - s.dir.y * s.u.x};
  const float k = spike_wavenumber(s.d);
  const float ax = axial / R;
  const float axw = (1.0f - ax * ax) * (1.0f - ax * ax);
  return spike_height(s.C0, k, dot(t, s.u), dot(t, vv)) * spike_taper(rr, R) * face * axw;
}

}  // namespace ferro
